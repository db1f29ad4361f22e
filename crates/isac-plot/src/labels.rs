//! Placing text labels beside markers without covering them: each label
//! tries a few offsets around its anchor and takes the first whose box hits
//! no marker and no label placed before it.

/// A box in pixels: left, top, right, bottom.
pub type PxBox = (i32, i32, i32, i32);

fn overlaps(a: PxBox, b: PxBox) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// Top-left corners for labels of `sizes` (w, h px) anchored at `anchors`
/// (px), avoiding the `markers` (boxes) and each other. Offsets are tried
/// right-above, right-below, left-above, left-below, then further out,
/// keeping inside `bounds`; a label with no free place takes the first
/// offset that is inside, else the first moved inside (it is never
/// dropped).
pub fn place(
    anchors: &[(i32, i32)],
    sizes: &[(i32, i32)],
    markers: &[PxBox],
    bounds: PxBox,
) -> Vec<(i32, i32)> {
    let mut taken: Vec<PxBox> = markers.to_vec();
    let mut out = Vec::with_capacity(anchors.len());
    for (&(ax, ay), &(w, h)) in anchors.iter().zip(sizes) {
        let mut candidates = Vec::new();
        for gap in [7, 16, 28] {
            candidates.extend([
                (ax + gap, ay - gap - h),
                (ax + gap, ay + gap),
                (ax - gap - w, ay - gap - h),
                (ax - gap - w, ay + gap),
            ]);
        }
        let inside = |&(x, y): &(i32, i32)| {
            x >= bounds.0 && y >= bounds.1 && x + w <= bounds.2 && y + h <= bounds.3
        };
        let free = candidates.iter().copied().find(|c| {
            inside(c)
                && !taken
                    .iter()
                    .any(|t| overlaps(*t, (c.0, c.1, c.0 + w, c.1 + h)))
        });
        // No free place: the first inside, else the first moved inside
        // (an anchor off the plot, e.g. a track leaving the view).
        let (x, y) = free
            .or_else(|| candidates.iter().copied().find(inside))
            .unwrap_or_else(|| {
                let (x, y) = candidates[0];
                (
                    x.clamp(bounds.0, (bounds.2 - w).max(bounds.0)),
                    y.clamp(bounds.1, (bounds.3 - h).max(bounds.1)),
                )
            });
        taken.push((x, y, x + w, y + h));
        out.push((x, y));
    }
    out
}

/// A square box of half-width `r` px around `(x, y)`.
pub fn around((x, y): (i32, i32), r: i32) -> PxBox {
    (x - r, y - r, x + r, y + r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_label_leaves_its_own_and_other_markers_uncovered() {
        let markers = [around((100, 100), 5), around((120, 80), 5)];
        let sizes = [(40, 12), (40, 12)];
        let at = place(&[(100, 100), (120, 80)], &sizes, &markers, (0, 0, 400, 400));
        let boxes: Vec<PxBox> = at
            .iter()
            .zip(sizes)
            .map(|(&(x, y), (w, h))| (x, y, x + w, y + h))
            .collect();
        for b in &boxes {
            for m in &markers {
                assert!(!overlaps(*b, *m), "label {b:?} covers marker {m:?}");
            }
        }
        assert!(!overlaps(boxes[0], boxes[1]), "{boxes:?}");
    }

    #[test]
    fn a_crowded_label_still_gets_a_place() {
        // Markers everywhere near the anchor: the label is kept anyway.
        let markers: Vec<PxBox> = (0..20)
            .flat_map(|i| (0..20).map(move |j| around((i * 10, j * 10), 6)))
            .collect();
        let at = place(&[(100, 100)], &[(30, 10)], &markers, (0, 0, 400, 400));
        assert_eq!(at.len(), 1);
    }

    #[test]
    fn a_label_near_the_edge_stays_inside_the_plot() {
        // Right-above would leave the plot at the top: it goes below.
        let at = place(
            &[(50, 5)],
            &[(30, 10)],
            &[around((50, 5), 4)],
            (0, 0, 200, 200),
        );
        let (x, y) = at[0];
        assert!(y >= 0 && x + 30 <= 200, "{at:?}");
        assert!(y > 5, "{at:?}");
        // An anchor above the plot: its label is moved inside.
        let at = place(&[(50, -30)], &[(30, 10)], &[], (0, 0, 200, 200));
        assert!(at[0].1 >= 0 && at[0].1 + 10 <= 200, "{at:?}");
    }
}
