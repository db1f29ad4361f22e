//! The array's answer to "can the detector report both?", for the
//! array-resolving detector (`detector.resolve = angle | clean`): a
//! range-Doppler cell's snapshot is fitted with up to three plane waves, so
//! two echoes the range-Doppler rule merges are still two detections when
//! the array tells them apart.
//!
//! **Criterion.** Two echoes are separated by the array when they are at
//! least one Rayleigh width apart in direction-cosine space, measured as an
//! ellipse over both axes: `(du C s)^2 + (dw R s)^2 >= 1`, with
//! `u = sin(azimuth)`, `w = sin(elevation)` (the cone angles), `C` columns,
//! `R` rows, `s` the spacing in wavelengths. `1 / (C s)` is the distance from
//! a uniform line array's beam peak to its first null: there the two
//! steering vectors are orthogonal, so the fit separates the two sources as
//! it would find each alone. On the 2 x 4 half-wavelength UPA that is
//! `du >= 0.5` (30 deg in azimuth at boresight: two echoes at +-15 deg) or
//! `dw >= 1` (elevation alone separates only echoes from the horizon to the
//! zenith); an axis with one element has no null and contributes nothing.
//!
//! **S/N it needs.** The weaker echo must stand within the array model's
//! floor of the stronger (`floor_db`: the fit's order test stops below
//! -25 dB of the snapshot, `isac_phy` resolve.rs's `ARRAY_MISMATCH`), and,
//! as for any echo, cross the CFAR threshold on its own; the second is not
//! modelled here (the ceiling is about suppression, the availability about
//! S/N), the first is. At the Rayleigh separation the order test's own
//! S/N needs (the `Gamma(3)` tail point, a few dB) are below the CFAR's.

use super::resolvable::{suppresses, Echo, MapLimits};
use isac_types::ArrayGeometry;

/// The array's resolution and the fit's floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrayResolution {
    /// Element rows (the elevation baseline).
    pub rows: u32,
    /// Element columns (the azimuth baseline).
    pub columns: u32,
    /// Element spacing, wavelengths.
    pub spacing_wavelengths: f64,
    /// How far below the stronger echo the weaker may be and still be
    /// fitted, dB (25: the array model's floor).
    pub floor_db: f64,
}

/// The array model's floor the PHY's fit stops at, dB below the snapshot.
pub const ARRAY_FLOOR_DB: f64 = 25.0;

impl ArrayResolution {
    /// The report's array description with the fit's floor.
    pub fn of(array: &ArrayGeometry, floor_db: f64) -> Self {
        ArrayResolution {
            rows: array.rows,
            columns: array.columns,
            spacing_wavelengths: array.spacing_m / array.wavelength_m,
            floor_db,
        }
    }

    /// Rayleigh width in `u = sin(azimuth)` (infinite for one column).
    pub fn rayleigh_u(&self) -> f64 {
        rayleigh(self.columns, self.spacing_wavelengths)
    }

    /// Rayleigh width in `w = sin(elevation)` (infinite for one row).
    pub fn rayleigh_w(&self) -> f64 {
        rayleigh(self.rows, self.spacing_wavelengths)
    }

    /// Separation of two directions (cone azimuth, elevation, deg) in
    /// Rayleigh widths, `sqrt((du / width_u)^2 + (dw / width_w)^2)`.
    pub fn separation_beamwidths(&self, a_deg: (f64, f64), b_deg: (f64, f64)) -> f64 {
        let s = |x: f64| x.to_radians().sin();
        let du = (s(a_deg.0) - s(b_deg.0)) / self.rayleigh_u();
        let dw = (s(a_deg.1) - s(b_deg.1)) / self.rayleigh_w();
        (du * du + dw * dw).sqrt()
    }

    /// True when the array separates two echoes: at least one Rayleigh width
    /// apart and the weaker within `floor_db` of the stronger.
    pub fn separates(&self, a: &Echo, b: &Echo) -> bool {
        let (lo, hi) = if a.strength < b.strength {
            (a.strength, b.strength)
        } else {
            (b.strength, a.strength)
        };
        self.separation_beamwidths(
            (a.azimuth_deg, a.elevation_deg),
            (b.azimuth_deg, b.elevation_deg),
        ) >= 1.0
            && lo * 10f64.powf(self.floor_db / 10.0) >= hi
    }
}

fn rayleigh(elements: u32, spacing_wavelengths: f64) -> f64 {
    if elements < 2 {
        f64::INFINITY
    } else {
        1.0 / (elements as f64 * spacing_wavelengths)
    }
}

/// The array-resolving detector's ceiling: an echo the range-Doppler rule
/// finds reportable (`base[i]`) stays so; one it does not is reportable when
/// it is inside the gate, outside the notch, and the array separates it
/// from every echo whose response suppresses it under the window rule.
///
/// # Panics
/// When `base` and `echoes` differ in length (a caller's bug).
pub fn resolvable_with_array(
    echoes: &[Echo],
    lim: &MapLimits,
    base: &[bool],
    array: &ArrayResolution,
) -> Vec<bool> {
    assert_eq!(base.len(), echoes.len(), "one base answer per echo");
    echoes
        .iter()
        .enumerate()
        .map(|(i, e)| {
            base[i]
                || (lim.on_map(e)
                    && !lim.in_notch(e)
                    && echoes
                        .iter()
                        .enumerate()
                        .all(|(j, o)| !suppresses(lim, (j, o), (i, e)) || array.separates(o, e)))
        })
        .collect()
}

#[cfg(test)]
#[path = "separable_tests.rs"]
mod tests;
