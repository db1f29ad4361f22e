//! One CPI of channel estimates, `H[occasion][port][tone]`.

use num_complex::Complex32;

/// Channel estimates of one coherent processing interval, stored contiguously
/// with the tone index fastest: element `(n, p, k)` is at
/// `(n * ports + p) * tones + k`.
#[derive(Debug, Clone, PartialEq)]
pub struct CpiFrame {
    /// CPI index on the sensor timeline.
    pub cpi: u64,
    /// Sensor time of the first occasion, seconds.
    pub t0_s: f64,
    /// Number of SRS occasions (slow time).
    pub occasions: usize,
    /// Number of receive ports.
    pub ports: usize,
    /// Number of SRS tones (fast frequency).
    pub tones: usize,
    /// The estimates, `occasions * ports * tones` values.
    pub data: Vec<Complex32>,
    /// The second SRS resource's estimates (staggered periodicity,
    /// `waveform.stagger_offset_s`), in `data`'s layout, each occasion the
    /// stagger offset after `data`'s; empty with one resource.
    pub second: Vec<Complex32>,
}

impl CpiFrame {
    /// A zeroed frame of the given shape.
    pub fn zeros(cpi: u64, t0_s: f64, occasions: usize, ports: usize, tones: usize) -> Self {
        CpiFrame {
            cpi,
            t0_s,
            occasions,
            ports,
            tones,
            data: vec![Complex32::new(0.0, 0.0); occasions * ports * tones],
            second: Vec::new(),
        }
    }

    /// Flat offset of `(occasion, port, tone 0)`.
    #[inline]
    pub fn offset(&self, occasion: usize, port: usize) -> usize {
        (occasion * self.ports + port) * self.tones
    }

    /// The tone vector of one occasion and port.
    #[inline]
    pub fn tones_of(&self, occasion: usize, port: usize) -> &[Complex32] {
        let o = self.offset(occasion, port);
        &self.data[o..o + self.tones]
    }

    /// Mutable tone vector of one occasion and port.
    #[inline]
    pub fn tones_of_mut(&mut self, occasion: usize, port: usize) -> &mut [Complex32] {
        let o = self.offset(occasion, port);
        let t = self.tones;
        &mut self.data[o..o + t]
    }
}
