//! Validation: raw file -> [`Scenario`] with derived quantities.

use crate::channel::ChannelConfig;
use crate::error::ScenarioError;
use crate::overrides::{self, Overrides};
use crate::raw::{RawScenario, RawSegment, RawTarget, RawWaveform};
use crate::trajectory::{Segment, Trajectory, Turn};
use isac_channel::{
    BudgetDetector, ChannelSettings, ChannelTarget, ReceiveArray, Rotors, SrsWaveform,
};
use isac_dsp::window::Window;
use isac_phy::testsignal::TestTarget;
use isac_phy::{DetectorConfig, PhySettings, WindowKind};
use isac_tracker::TrackerConfig;
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use isac_types::{ArrayFrame, BistaticGeometry, FieldError, Vec3};
use serde::Serialize;

/// Scene boundary (ground plane) and timeline.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    /// West edge, m.
    pub x_min_m: f64,
    /// East edge, m.
    pub x_max_m: f64,
    /// South edge, m.
    pub y_min_m: f64,
    /// North edge, m.
    pub y_max_m: f64,
    /// Altitude ceiling, m.
    pub z_max_m: f64,
    /// Run length, s.
    pub duration_s: f64,
}

impl Scene {
    /// True when `p` lies inside the ground boundary and between 0 and the ceiling.
    pub fn contains(&self, p: Vec3) -> bool {
        p.x >= self.x_min_m
            && p.x <= self.x_max_m
            && p.y >= self.y_min_m
            && p.y <= self.y_max_m
            && p.z >= 0.0
            && p.z <= self.z_max_m
    }
}

/// The gNB receive array.
#[derive(Debug, Clone, Serialize)]
pub struct Gnb {
    /// Phase centre, ENU m.
    pub position_m: Vec3,
    /// Element rows (elevation baseline).
    pub rows: usize,
    /// Element columns (azimuth baseline).
    pub columns: usize,
    /// Element spacing, wavelengths.
    pub spacing_wavelengths: f64,
    /// Boresight in the ground plane, deg from +x towards +y.
    pub boresight_deg: f64,
    /// Orientation (derived from `boresight_deg`).
    pub array: ArrayFrame,
    /// Noise figure, dB.
    pub noise_figure_db: f64,
}

impl Gnb {
    /// Number of receive ports (`rows * columns`), port index `row * columns + column`.
    pub fn ports(&self) -> usize {
        self.rows * self.columns
    }
}

/// The SRS transmitter.
#[derive(Debug, Clone, Serialize)]
pub struct Ue {
    /// Position, ENU m.
    pub position_m: Vec3,
    /// Transmit power, dBm.
    pub tx_power_dbm: f64,
}

/// Waveform, with the quantities every later stage derives from it.
#[derive(Debug, Clone, Serialize)]
pub struct Waveform {
    /// The waveform as written (carrier, SCS, PRBs, comb, period, FFT sizes);
    /// its fields read through `Deref` (`s.waveform.carrier_hz`).
    #[serde(flatten)]
    pub params: RawWaveform,
    /// Wavelength, m.
    pub wavelength_m: f64,
    /// Number of SRS tones `srs_prbs * 12 / comb`.
    pub srs_tones: usize,
    /// Spacing between SRS tones `scs * comb`, Hz.
    pub tone_spacing_hz: f64,
    /// SRS aperture `srs_tones * tone_spacing`, Hz (sets range resolution).
    pub srs_bandwidth_hz: f64,
    /// Occupied carrier bandwidth `carrier_prbs * 12 * scs`, Hz (sets the noise floor).
    pub occupied_bandwidth_hz: f64,
    /// Range resolution `c / B`, m.
    pub range_resolution_m: f64,
    /// Zero-padded range bin `c / (tone_spacing * range_fft_size)`, m.
    pub range_bin_m: f64,
    /// CPI duration `occasions * period`, s.
    pub cpi_duration_s: f64,
    /// Doppler (range-rate) resolution `lambda / T_CPI`, m/s.
    pub doppler_resolution_mps: f64,
    /// Doppler FFT bin in range rate `lambda / (period * doppler_fft_size)`, m/s.
    pub doppler_bin_mps: f64,
    /// Unambiguous range-rate half-span `lambda / (2 period)`, m/s.
    pub range_rate_nyquist_mps: f64,
}

impl std::ops::Deref for Waveform {
    type Target = RawWaveform;
    fn deref(&self) -> &RawWaveform {
        &self.params
    }
}

impl Waveform {
    /// Baseband frequency offset of SRS tone `k` relative to the carrier, Hz.
    pub fn tone_offset_hz(&self, k: usize) -> f64 {
        let sc = self.srs_start_prb * 12 + self.comb_offset + k * self.comb;
        let centre = self.carrier_prbs as f64 * 12.0 / 2.0;
        (sc as f64 - centre) * self.scs_hz
    }
}

/// One validated target.
#[derive(Debug, Clone, Serialize)]
pub struct Target {
    /// Unique name.
    pub name: String,
    /// Declared RCS, dBsm.
    pub rcs_dbsm: f64,
    /// Trajectory.
    pub trajectory: Trajectory,
    /// Rotor blades (`None`: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotors: Option<Rotors>,
}

/// A validated scenario: every value a run uses, with derived quantities.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Scene boundary and timeline.
    pub scene: Scene,
    /// gNB array.
    pub gnb: Gnb,
    /// The UE of pair 1 (the one the chain synthesizes).
    pub ue: Ue,
    /// Every UE with its SRS resource, pair 1 first (recorded only when the
    /// scene has several).
    #[serde(skip_serializing_if = "one_pair")]
    pub ues: Vec<crate::PairUe>,
    /// The single-pair scenario of each UE after the first (the design
    /// screens run one per pair).
    #[serde(skip)]
    pub other_pairs: Vec<Scenario>,
    /// Waveform.
    pub waveform: Waveform,
    /// Channel emulator settings.
    pub channel: ChannelConfig,
    /// PHY settings.
    pub detector: DetectorConfig,
    /// Tracker settings.
    pub tracker: TrackerConfig,
    /// Targets.
    pub targets: Vec<Target>,
    /// Number of whole CPIs in the run.
    pub cpi_count: u64,
    /// How the run and replays of it publish and score (`[eval]`).
    pub eval: isac_eval::EvalSettings,
    /// The deprecated `[tracker]` keys the file or `--set` used, each with
    /// its new spelling (also logged as warnings).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tracker_deprecations: Vec<isac_tracker::Deprecation>,
}

fn one_pair(ues: &[crate::PairUe]) -> bool {
    ues.len() <= 1
}

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        ScenarioError::Field {
            file: self.file.to_string(),
            field: field.into(),
            message: message.into(),
        }
    }
    fn finite(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be a finite number, got {v}")))
        }
    }
    fn positive(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        self.finite(field, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be positive, got {v}")))
        }
    }
    fn nonzero(&self, field: &str, v: usize) -> Result<usize, ScenarioError> {
        if v > 0 {
            Ok(v)
        } else {
            Err(self.err(field, "must be at least 1, got 0"))
        }
    }
    fn vec3(&self, field: &str, a: [f64; 3]) -> Result<Vec3, ScenarioError> {
        for (i, v) in a.iter().enumerate() {
            self.finite(&format!("{field}[{i}]"), *v)?;
        }
        Ok(Vec3::from_array(a))
    }
}

impl Scenario {
    /// Read and validate a scenario file, applying `key=value` overrides.
    pub fn load(path: &str, overrides: &Overrides) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: path.to_string(),
            source,
        })?;
        Scenario::from_toml_str(&text, path, overrides)
    }

    /// Validate scenario text; `file` names it in errors.
    pub fn from_toml_str(
        text: &str,
        file: &str,
        overrides: &Overrides,
    ) -> Result<Scenario, ScenarioError> {
        let mut table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ScenarioError::Syntax {
                    file: file.to_string(),
                    message: one_line(&e),
                })?;
        let mut keys = Vec::with_capacity(overrides.len());
        for o in overrides.iter() {
            overrides::apply(&mut table, &o.key, o.value.clone())?;
            keys.push((o.key.clone(), o.text.clone()));
        }
        // Before the preset is laid under: its table holds every key.
        let written = crate::nms_window::written(&table);
        let notes = crate::tracker_preset::apply_preset(&mut table, file)
            .map_err(|e| attribute_to_override(e, &keys))?;
        let mut s = Scenario::from_table(table, file, written).map_err(|e| {
            attribute_to_override(crate::tracker_preset::name_as_written(e, &notes), &keys)
        })?;
        s.tracker_deprecations = notes;
        Ok(s)
    }

    /// Deserialize a TOML tree, take the tracker keys it does not write from
    /// the stages they model (`written`: those it writes), and validate.
    fn from_table(
        table: toml::Table,
        file: &str,
        written: crate::nms_window::Written,
    ) -> Result<Scenario, ScenarioError> {
        let mut raw: RawScenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| {
                let field = e.path().to_string();
                ScenarioError::Field {
                    file: file.to_string(),
                    field: if field == "." {
                        "(top level)".into()
                    } else {
                        field
                    },
                    message: crate::suggest::did_you_mean(e.into_inner().message()),
                }
            })?;
        crate::nms_window::derive(&mut raw, written);
        Scenario::validate(raw, file)
    }

    /// Turn a raw file into a validated scenario. The tracker's
    /// unresolved-target window must already equal the detector's NMS radii
    /// ([`Scenario::from_toml_str`] fills the keys a file leaves out).
    pub fn validate(raw: RawScenario, file: &str) -> Result<Scenario, ScenarioError> {
        let c = Ctx { file };
        if raw.name.trim().is_empty() {
            return Err(c.err("name", "must not be empty"));
        }
        // Scene.
        let s = &raw.scene;
        for (f, v) in [
            ("scene.x_min_m", s.x_min_m),
            ("scene.x_max_m", s.x_max_m),
            ("scene.y_min_m", s.y_min_m),
            ("scene.y_max_m", s.y_max_m),
        ] {
            c.finite(f, v)?;
        }
        if s.x_max_m <= s.x_min_m {
            return Err(c.err("scene.x_max_m", "must exceed scene.x_min_m"));
        }
        if s.y_max_m <= s.y_min_m {
            return Err(c.err("scene.y_max_m", "must exceed scene.y_min_m"));
        }
        c.positive("scene.z_max_m", s.z_max_m)?;
        let volume = s.volume.unwrap_or(isac_tracker::VolumeBox {
            x_min_m: s.x_min_m,
            x_max_m: s.x_max_m,
            y_min_m: s.y_min_m,
            y_max_m: s.y_max_m,
            z_max_m: s.z_max_m,
        });
        isac_tracker::VolumeSettings {
            bounds: Some(volume),
            ..isac_tracker::VolumeSettings::default()
        }
        .validate()
        .map_err(|e| c.err(e.key.replace("volume.bounds.", "scene.volume."), e.message))?;

        // gNB and UE.
        let g = &raw.gnb;
        let gnb_pos = c.vec3("gnb.position_m", g.position_m)?;
        c.nonzero("gnb.rows", g.rows)?;
        c.nonzero("gnb.columns", g.columns)?;
        crate::ranges::check_array(file, g.rows, g.columns)?;
        c.positive("gnb.spacing_wavelengths", g.spacing_wavelengths)?;
        c.finite("gnb.boresight_deg", g.boresight_deg)?;
        c.finite("gnb.noise_figure_db", g.noise_figure_db)?;
        if g.noise_figure_db < 0.0 {
            return Err(c.err("gnb.noise_figure_db", "must not be negative"));
        }
        let for_pairs = (raw.ue.len() > 1).then(|| raw.clone());

        // Waveform.
        let w = &raw.waveform;
        crate::ranges::check_carrier(file, w.carrier_hz)?;
        c.positive("waveform.scs_hz", w.scs_hz)?;
        c.positive("waveform.srs_period_s", w.srs_period_s)?;
        c.nonzero("waveform.carrier_prbs", w.carrier_prbs)?;
        if w.carrier_prbs > MAX_CARRIER_PRBS {
            return Err(c.err(
                "waveform.carrier_prbs",
                format!(
                    "{} PRBs is more than the {MAX_CARRIER_PRBS} of any NR carrier (TS 38.101)",
                    w.carrier_prbs
                ),
            ));
        }
        c.nonzero("waveform.srs_prbs", w.srs_prbs)?;
        if !(w.comb == 2 || w.comb == 4 || w.comb == 8) {
            return Err(c.err(
                "waveform.comb",
                format!("must be 2, 4 or 8, got {}", w.comb),
            ));
        }
        if w.comb_offset >= w.comb {
            return Err(c.err("waveform.comb_offset", "must be below the comb"));
        }
        // carrier_prbs is bounded above; start and count are not yet.
        if w.srs_prbs > w.carrier_prbs || w.srs_start_prb > w.carrier_prbs - w.srs_prbs {
            return Err(c.err(
                "waveform.srs_prbs",
                format!(
                    "SRS PRBs {}..{} do not fit in the {}-PRB carrier",
                    w.srs_start_prb,
                    w.srs_start_prb as u128 + w.srs_prbs as u128,
                    w.carrier_prbs
                ),
            ));
        }
        if !(w.srs_prbs * 12).is_multiple_of(w.comb) {
            return Err(c.err(
                "waveform.srs_prbs",
                "12 x srs_prbs must be a multiple of the comb",
            ));
        }
        let max_cs = if w.comb == 4 {
            12
        } else if w.comb == 8 {
            6
        } else {
            8
        };
        if w.cyclic_shift >= max_cs {
            return Err(c.err("waveform.cyclic_shift", format!("must be below {max_cs}")));
        }
        if w.sequence_group >= 30 {
            return Err(c.err("waveform.sequence_group", "must be below 30"));
        }
        crate::ranges::check_numerology(file, w)?;
        c.nonzero("waveform.occasions_per_cpi", w.occasions_per_cpi)?;
        let tones = w.srs_prbs * 12 / w.comb;
        if w.range_fft_size < tones {
            return Err(c.err(
                "waveform.range_fft_size",
                format!("must be at least the {tones} SRS tones"),
            ));
        }
        // Upper bounds keep every later size product (maps, FFT plans, the
        // PHY's per-bin notch check) finite; no CPI needs more.
        for (key, n) in [
            ("waveform.range_fft_size", w.range_fft_size),
            ("waveform.doppler_fft_size", w.doppler_fft_size),
        ] {
            if n > MAX_FFT_SIZE {
                return Err(c.err(key, format!("must be at most {}", MAX_FFT_SIZE)));
            }
        }
        if w.doppler_fft_size < w.occasions_per_cpi {
            return Err(c.err(
                "waveform.doppler_fft_size",
                format!(
                    "must be at least occasions_per_cpi ({})",
                    w.occasions_per_cpi
                ),
            ));
        }
        crate::ranges::check_cpi_working_set(file, w, g.rows * g.columns, tones)?;
        crate::stagger::check(w, raw.channel.ofdm_time_domain, raw.ue.len())
            .map_err(|(f, m)| c.err(f, m))?;
        if w.stagger_offset_s.is_some() && !raw.detector.range_walk.is_off() {
            return Err(c.err(
                "detector.range_walk",
                "the staggered pair's fold is read from the unfocused maps of both resources: \
                 with waveform.stagger_offset_s set, range_walk must be \"off\"",
            ));
        }
        let wavelength_m = SPEED_OF_LIGHT_MPS / w.carrier_hz;
        let tone_spacing_hz = w.scs_hz * w.comb as f64;
        let srs_bandwidth_hz = tones as f64 * tone_spacing_hz;
        let cpi_duration_s = w.occasions_per_cpi as f64 * w.srs_period_s;
        let waveform = Waveform {
            params: w.clone(),
            wavelength_m,
            srs_tones: tones,
            tone_spacing_hz,
            srs_bandwidth_hz,
            occupied_bandwidth_hz: w.carrier_prbs as f64 * 12.0 * w.scs_hz,
            range_resolution_m: SPEED_OF_LIGHT_MPS / srs_bandwidth_hz,
            range_bin_m: SPEED_OF_LIGHT_MPS / (tone_spacing_hz * w.range_fft_size as f64),
            cpi_duration_s,
            doppler_resolution_mps: wavelength_m / cpi_duration_s,
            doppler_bin_mps: wavelength_m / (w.srs_period_s * w.doppler_fft_size as f64),
            range_rate_nyquist_mps: wavelength_m / (2.0 * w.srs_period_s),
        };

        let ues = crate::ues::resolve(&raw, file, gnb_pos)?;
        let ue = Ue {
            position_m: ues[0].position_m,
            tx_power_dbm: ues[0].tx_power_dbm,
        };

        let section = |sec: &str, e: FieldError| c.err(format!("{sec}.{}", e.key), e.message);
        raw.detector
            .validate()
            .map_err(|e| section("detector", e))?;
        raw.tracker.validate().map_err(|e| section("tracker", e))?;
        crate::nms_window::check(&raw.tracker, &raw.detector, file)?;
        validate_channel(&c, &raw.channel)?;
        let names: Vec<&str> = raw.targets.iter().map(|t| t.name.as_str()).collect();
        raw.channel
            .realism
            .validate(&names)
            .map_err(|(f, m)| c.err(f, m))?;

        // Targets.
        let mut targets = Vec::with_capacity(raw.targets.len());
        let scene_bounds = Scene {
            x_min_m: s.x_min_m,
            x_max_m: s.x_max_m,
            y_min_m: s.y_min_m,
            y_max_m: s.y_max_m,
            z_max_m: s.z_max_m,
            duration_s: 0.0,
        };
        for (i, t) in raw.targets.iter().enumerate() {
            let tgt = validate_target(&c, i, t, &scene_bounds)?;
            if targets.iter().any(|o: &Target| o.name == tgt.name) {
                return Err(c.err(
                    format!("targets[{i}].name"),
                    format!("`{}` is used twice", tgt.name),
                ));
            }
            targets.push(tgt);
        }
        crate::ranges::check_physical(file, &raw)?;
        let duration_s = match s.duration_s {
            Some(d) => c.positive("scene.duration_s", d)?,
            None => {
                let end = targets
                    .iter()
                    .map(|t| t.trajectory.end_time_s())
                    .fold(0.0f64, f64::max);
                if end <= 0.0 {
                    return Err(c.err(
                        "scene.duration_s",
                        "is required when the scene has no targets",
                    ));
                }
                end
            }
        };
        let cpis = (duration_s / cpi_duration_s + 1e-9).floor();
        if cpis > MAX_CPIS as f64 {
            return Err(c.err(
                "scene.duration_s",
                format!(
                    "{duration_s} s is {cpis:.3e} CPIs of {cpi_duration_s} s, more than the {MAX_CPIS} \
                     any stage accepts{}",
                    if s.duration_s.is_none() {
                        " (the scene lasts until the slowest target finishes its waypoints: \
                         check targets[].speed_mps, or set scene.duration_s)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        let cpi_count = cpis as u64;
        if cpi_count == 0 {
            return Err(c.err(
                "scene.duration_s",
                format!("{duration_s} s is shorter than one CPI ({cpi_duration_s} s)"),
            ));
        }
        let scenario = Scenario {
            name: raw.name.clone(),
            description: raw.description.clone(),
            scene: Scene {
                duration_s,
                ..scene_bounds
            },
            gnb: Gnb {
                position_m: gnb_pos,
                rows: g.rows,
                columns: g.columns,
                spacing_wavelengths: g.spacing_wavelengths,
                boresight_deg: g.boresight_deg,
                array: ArrayFrame::from_boresight_deg(g.boresight_deg),
                noise_figure_db: g.noise_figure_db,
            },
            ue,
            ues,
            other_pairs: Vec::new(),
            waveform,
            channel: raw.channel,
            detector: raw.detector,
            // The scene declares the volume unless `[tracker.volume]`
            // gives its own box.
            tracker: isac_tracker::TrackerConfig {
                volume: isac_tracker::VolumeSettings {
                    bounds: raw.tracker.volume.bounds.or(Some(volume)),
                    ..raw.tracker.volume
                },
                ..raw.tracker
            },
            targets,
            cpi_count,
            eval: eval_section(&c, &raw.eval)?,
            tracker_deprecations: Vec::new(),
        };
        // The stages' cross-section checks (CFAR window against the
        // transforms, gate against the range transform, ...), before any
        // output exists.
        scenario
            .phy_settings()
            .validate()
            .map_err(|e| c.err(e.key, e.message))?;
        let mut scenario = scenario;
        if let Some(r) = for_pairs {
            for k in 1..scenario.ues.len() {
                let pair = crate::ues::pair_scenario(&r, file, k, &scenario.ues[k])?;
                scenario.other_pairs.push(pair);
            }
        }
        Ok(scenario)
    }

    /// The single-pair scenario of UE `k` (0: this one): the scene as that
    /// UE's bistatic pair alone sees it, with its own SRS resource.
    pub fn pair(&self, k: usize) -> Option<&Scenario> {
        match k {
            0 => Some(self),
            _ => self.other_pairs.get(k - 1),
        }
    }

    /// Refuse a scene of several UEs where only pair 1 would be used:
    /// `what` (e.g. "a run") would drop `ue[1..]` silently otherwise.
    pub fn single_pair(&self, what: &str) -> Result<(), ScenarioError> {
        if self.pair_count() <= 1 {
            return Ok(());
        }
        Err(ScenarioError::Field {
            file: self.name.clone(),
            field: "ue".into(),
            message: format!(
                "declares {} UEs; {what} synthesizes one UE's SRS (pair 1) and would drop \
                 ue[1..]; `isac design` screens every pair",
                self.pair_count()
            ),
        })
    }

    /// Refuse a scene the multistatic chain cannot synthesize faithfully:
    /// two UEs whose resources meet on one symbol and one comb offset,
    /// separated by cyclic shift only. Their SRS share the tones, and the
    /// gNB tells them apart only by each UE's cyclic-shift window in the
    /// delay domain; the chain synthesizes each pair on its own tones and
    /// does not model what one UE's direct path and echoes leak into the
    /// other's window, so it refuses the configuration (naming both UEs'
    /// fields) rather than assume the leakage away. Different comb offsets,
    /// symbols or meeting-free slot offsets occupy disjoint REs and run
    /// (docs/channel.md, "Several UEs"); comb offsets on one symbol only
    /// without a carrier frequency offset (`channel.impairments.cfo_sigma_hz`
    /// 0), as a static direct path then leaks nothing into the other comb.
    pub fn chain_pairs(&self, what: &str) -> Result<(), ScenarioError> {
        for j in 1..self.ues.len() {
            for i in 0..j {
                let (a, b) = (&self.ues[i].resource, &self.ues[j].resource);
                let cfo_hz = self.channel.impairments.cfo_sigma_hz;
                if a.meets(b) && a.comb_offset != b.comb_offset && cfo_hz > 0.0 {
                    return Err(ScenarioError::Field {
                        file: self.name.clone(),
                        field: "channel.impairments.cfo_sigma_hz".into(),
                        message: format!(
                            "is {cfo_hz} Hz while ue[{i}] and ue[{j}] share symbol {} on comb \
                             offsets {} and {} (ue[{i}].comb_offset, ue[{j}].comb_offset): a \
                             frequency offset leaks (pi eps)^2 / 4 of each UE's direct path \
                             into the other's comb, which {what} does not model; put one on \
                             another symbol or slot_offset, or set cfo_sigma_hz = 0",
                            a.symbol, a.comb_offset, b.comb_offset
                        ),
                    });
                }
                if a.meets(b) && a.comb_offset == b.comb_offset {
                    return Err(ScenarioError::Field {
                        file: self.name.clone(),
                        field: format!("ue[{j}].cyclic_shift"),
                        message: format!(
                            "ue[{i}] and ue[{j}] send on one symbol ({}) and one comb offset \
                             ({}), separated by cyclic shift only (ue[{i}].cyclic_shift {} and \
                             ue[{j}].cyclic_shift {}); {what} synthesizes each UE on its own \
                             REs and does not model the cyclic-shift window's leakage between \
                             them: give ue[{j}] another comb_offset, symbol or slot_offset",
                            a.symbol, a.comb_offset, a.cyclic_shift, b.cyclic_shift
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The single-pair scenario a one-pair command (`isac paths`, `isac
    /// link-budget`) looks at: UE `ue` (1-based) when given, else the only
    /// one; a scene of several UEs must name one.
    pub fn pick_pair(&self, ue: Option<usize>) -> Result<&Scenario, ScenarioError> {
        let n = self.pair_count();
        let err = |message: String| ScenarioError::Field {
            file: self.name.clone(),
            field: "ue".into(),
            message,
        };
        match ue {
            None if n == 1 => Ok(self),
            None => Err(err(format!("declares {n} UEs; name one with --ue 1..{n}"))),
            Some(k) => k
                .checked_sub(1)
                .and_then(|i| self.pair(i))
                .ok_or_else(|| err(format!("has no UE {k}: --ue takes 1..{n}"))),
        }
    }

    /// Number of bistatic pairs (UEs) the scene declares.
    pub fn pair_count(&self) -> usize {
        self.ues.len().max(1)
    }

    /// The PHY sensing stage's settings: `[detector]` plus the waveform and
    /// array a receiver is configured with, the range gate resolved.
    pub fn phy_settings(&self) -> PhySettings {
        let w = &self.waveform;
        PhySettings {
            detector: self.detector.clone(),
            geometry: self.geometry(),
            rows: self.gnb.rows,
            columns: self.gnb.columns,
            spacing_wavelengths: self.gnb.spacing_wavelengths,
            carrier_hz: w.carrier_hz,
            wavelength_m: w.wavelength_m,
            occasions: w.occasions_per_cpi,
            srs_period_s: w.srs_period_s,
            tone_offsets_hz: (0..w.srs_tones).map(|k| w.tone_offset_hz(k)).collect(),
            range_fft_size: w.range_fft_size,
            doppler_fft_size: w.doppler_fft_size,
            range_bin_m: w.range_bin_m,
            range_resolution_m: w.range_resolution_m,
            doppler_bin_mps: w.doppler_bin_mps,
            doppler_resolution_mps: w.doppler_resolution_mps,
            range_gate_m: self.range_gate_m(),
            stagger_offset_s: w.stagger_offset_s,
        }
    }

    /// The channel emulator's settings: `[channel]` plus the scene it
    /// emulates (waveform, array, bistatic pair, targets, timeline).
    pub fn channel_settings(&self) -> ChannelSettings {
        let w = &self.waveform;
        ChannelSettings {
            name: self.name.clone(),
            channel: self.channel.clone(),
            waveform: SrsWaveform {
                carrier_hz: w.carrier_hz,
                wavelength_m: w.wavelength_m,
                scs_hz: w.scs_hz,
                carrier_prbs: w.carrier_prbs,
                srs_start_prb: w.srs_start_prb,
                comb: w.comb,
                comb_offset: w.comb_offset,
                cyclic_shift: w.cyclic_shift,
                sequence_group: w.sequence_group,
                srs_tones: w.srs_tones,
                tone_spacing_hz: w.tone_spacing_hz,
                occupied_bandwidth_hz: w.occupied_bandwidth_hz,
                srs_period_s: w.srs_period_s,
                occasions_per_cpi: w.occasions_per_cpi,
                cpi_duration_s: w.cpi_duration_s,
                stagger_offset_s: w.stagger_offset_s,
            },
            array: ReceiveArray {
                rows: self.gnb.rows,
                columns: self.gnb.columns,
                spacing_wavelengths: self.gnb.spacing_wavelengths,
                noise_figure_db: self.gnb.noise_figure_db,
            },
            geometry: self.geometry(),
            tx_power_dbm: self.ue.tx_power_dbm,
            targets: self
                .targets
                .iter()
                .map(|t| ChannelTarget {
                    name: t.name.clone(),
                    rcs_dbsm: t.rcs_dbsm,
                    trajectory: t.trajectory.clone(),
                    rotors: t.rotors,
                })
                .collect(),
            cpi_count: self.cpi_count,
            duration_s: self.scene.duration_s,
        }
    }

    /// The detector facts `isac_channel::link_budget` predicts the cell S/N
    /// with: the `[detector]` windows and zero-Doppler notch.
    pub fn budget_detector(&self) -> BudgetDetector {
        let taper = |k: WindowKind| match k {
            WindowKind::Rect => Window::Rect,
            WindowKind::Hann => Window::Hann,
            WindowKind::Blackman => Window::BlackmanHarris,
        };
        BudgetDetector {
            range_window: taper(self.detector.range_window),
            doppler_window: taper(self.detector.doppler_window),
            notch_halfwidth_mps: self.detector.notch_halfwidth_mps,
        }
    }

    /// The targets live at `t_s`: their indices into `targets` and their
    /// true `(position m, velocity m/s)`, in target order.
    pub fn live_states_at(&self, t_s: f64) -> (Vec<usize>, Vec<(Vec3, Vec3)>) {
        self.targets
            .iter()
            .enumerate()
            .filter_map(|(i, t)| Some((i, t.trajectory.state_at(t_s)?)))
            .unzip()
    }

    /// Truth of every live target at the reference time of CPI `cpi`.
    pub fn truth_at_cpi(&self, cpi: u64) -> Vec<isac_types::TruthSample> {
        let t = self.cpi_time_s(cpi);
        self.targets
            .iter()
            .filter_map(|tg| {
                tg.trajectory
                    .state_at(t)
                    .map(|(p, v)| isac_types::TruthSample {
                        t,
                        target: tg.name.clone(),
                        position_m: p,
                        velocity_mps: v,
                    })
            })
            .collect()
    }

    /// The targets alive at the reference time of `cpi`, for the PHY's
    /// test-signal generator (oracle tests and `isac bench phy`).
    pub fn phy_test_targets(&self, cpi: u64) -> Vec<TestTarget> {
        let tc = self.cpi_time_s(cpi);
        self.targets
            .iter()
            .filter_map(|t| {
                t.trajectory.state_at(tc).map(|(p, v)| TestTarget {
                    position_m: p,
                    velocity_mps: v,
                    rcs_dbsm: t.rcs_dbsm,
                })
            })
            .collect()
    }

    /// The bistatic pair of this scene.
    pub fn geometry(&self) -> BistaticGeometry {
        BistaticGeometry {
            gnb_m: self.gnb.position_m,
            ue_m: self.ue.position_m,
            array: self.gnb.array,
        }
    }

    /// Sensor time of occasion `n` of CPI `k`, s.
    pub fn occasion_time_s(&self, cpi: u64, occasion: usize) -> f64 {
        (cpi as f64 * self.waveform.occasions_per_cpi as f64 + occasion as f64)
            * self.waveform.srs_period_s
    }

    /// Reference time of CPI `k`: the mean of its occasion times, s. Truth,
    /// detections and tracks of that CPI are all stamped with it, because the
    /// range and Doppler estimates of a CPI are centroids over its occasions.
    pub fn cpi_time_s(&self, cpi: u64) -> f64 {
        self.occasion_time_s(cpi, 0)
            + 0.5 * (self.waveform.occasions_per_cpi as f64 - 1.0) * self.waveform.srs_period_s
    }

    /// Excess-range gate the detector processes, `(min, max)` m. The default
    /// maximum is the farthest corner of the declared surveillance volume
    /// (the scene boundary) at min(ceiling, 150 m), so a generous default
    /// ceiling does not widen the gate for nothing. It never reads the
    /// targets: a deployed detector does not know where they will fly.
    pub fn range_gate_m(&self) -> (f64, f64) {
        let max = self.detector.range_gate_max_m.unwrap_or_else(|| {
            let g = self.geometry();
            let s = &self.scene;
            let z = s.z_max_m.min(150.0);
            [s.x_min_m, s.x_max_m]
                .iter()
                .flat_map(|&x| [s.y_min_m, s.y_max_m].map(|y| Vec3::new(x, y, z)))
                .map(|p| g.excess_range_m(p))
                .fold(0.0, f64::max)
        });
        (self.detector.range_gate_min_m, max)
    }
}

/// Most PRBs of an NR carrier (TS 38.101-1/-2 maximum transmission
/// bandwidth configuration): bounds the SRS tones every stage allocates for.
pub const MAX_CARRIER_PRBS: usize = 275;

/// Largest range or Doppler transform a scenario may ask for (2^20 points):
/// far past any CPI's, small enough that every size derived from it is finite.
pub const MAX_FFT_SIZE: usize = 1 << 20;

/// Most CPIs of any scenario (about 15 days of sensor time at the paper's
/// 0.64 s CPI): a bound on every per-CPI allocation of every stage. A run
/// has its own, lower and configurable, limit.
pub const MAX_CPIS: u64 = 2_000_000;

/// The `[eval]` section through `EvalSettings`, its errors as field errors.
fn eval_section(c: &Ctx<'_>, t: &toml::Table) -> Result<isac_eval::EvalSettings, ScenarioError> {
    let json = serde_json::to_value(t).map_err(|e| c.err("eval", e.to_string()))?;
    let map = json.as_object().cloned().unwrap_or_default();
    isac_eval::EvalSettings::from_section(&map).map_err(|e| match e {
        isac_eval::EvalError::Config { field, message } => c.err(field, message),
        other => c.err("eval", other.to_string()),
    })
}

/// Say so when a field error concerns a key an override wrote.
fn attribute_to_override(e: ScenarioError, keys: &[(String, String)]) -> ScenarioError {
    let ScenarioError::Field { field, .. } = &e else {
        return e;
    };
    let norm = overrides::dotted_key(field).unwrap_or_else(|| field.clone());
    let hit = keys.iter().rev().find(|(k, _)| {
        *k == norm || norm.starts_with(&format!("{k}.")) || k.starts_with(&format!("{norm}."))
    });
    match hit {
        Some((_, arg)) => ScenarioError::FromOverride {
            inner: Box::new(e),
            arg: arg.clone(),
        },
        None => e,
    }
}

fn validate_target(
    c: &Ctx,
    i: usize,
    t: &RawTarget,
    scene: &Scene,
) -> Result<Target, ScenarioError> {
    let f = |n: &str| format!("targets[{i}].{n}");
    if t.name.trim().is_empty() {
        return Err(c.err(f("name"), "must not be empty"));
    }
    c.finite(&f("rcs_dbsm"), t.rcs_dbsm)?;
    if let Some(v) = t.speed_mps {
        c.positive(&f("speed_mps"), v)?;
    }
    c.finite(&f("start_time_s"), t.start_time_s)?;
    if t.start_time_s < 0.0 {
        return Err(c.err(f("start_time_s"), "must not be negative"));
    }
    let inside = |field: String, w: [f64; 3]| -> Result<Vec3, ScenarioError> {
        let p = c.vec3(&field, w)?;
        if !scene.contains(p) {
            return Err(c.err(
                field,
                format!(
                    "({}, {}, {}) is outside the scene boundary x {}..{}, y {}..{}, z 0..{}",
                    p.x,
                    p.y,
                    p.z,
                    scene.x_min_m,
                    scene.x_max_m,
                    scene.y_min_m,
                    scene.y_max_m,
                    scene.z_max_m
                ),
            ));
        }
        Ok(p)
    };
    let level_err = |field: String| {
        c.err(
            field,
            "a level target needs every point at one altitude (set level = false to climb)",
        )
    };
    let trajectory = match (&t.waypoints_m, t.start_m) {
        (Some(_), Some(_)) => {
            return Err(c.err(
                f("start_m"),
                "write either waypoints_m or start_m with segments, not both",
            ))
        }
        (Some(wp), None) => {
            if !t.segments.is_empty() {
                return Err(c.err(f("segments"), "needs start_m, not waypoints_m"));
            }
            let Some(speed) = t.speed_mps else {
                return Err(c.err(f("speed_mps"), "is required with waypoints_m"));
            };
            if t.accel_mps2.is_some() {
                return Err(c.err(
                    f("accel_mps2"),
                    "applies to segments (waypoints_m fly at one speed)",
                ));
            }
            if wp.len() < 2 {
                return Err(c.err(f("waypoints_m"), "needs at least two waypoints"));
            }
            let mut wps = Vec::with_capacity(wp.len());
            for (j, w) in wp.iter().enumerate() {
                let p = inside(f(&format!("waypoints_m[{j}]")), *w)?;
                if let Some(prev) = wps.last() {
                    if (p - *prev).norm() < 1e-6 {
                        return Err(c.err(
                            f(&format!("waypoints_m[{j}]")),
                            "repeats the previous waypoint",
                        ));
                    }
                }
                wps.push(p);
            }
            if t.level && wps.iter().any(|p| (p.z - wps[0].z).abs() > 1e-9) {
                return Err(level_err(f("waypoints_m")));
            }
            Trajectory::new(wps, speed, t.start_time_s)
        }
        (None, Some(start)) => {
            let start = inside(f("start_m"), start)?;
            if let Some(a) = t.accel_mps2 {
                c.positive(&f("accel_mps2"), a)?;
            }
            let mut segs = Vec::with_capacity(t.segments.len());
            for (k, sg) in t.segments.iter().enumerate() {
                let sf = |n: &str| f(&format!("segments[{k}].{n}"));
                segs.push(validate_segment(c, t, sg, &sf, &inside)?);
                if let (true, Segment::Fly { to_m, .. }) = (t.level, segs[k]) {
                    if (to_m.z - start.z).abs() > 1e-9 {
                        return Err(level_err(sf("to_m")));
                    }
                }
            }
            crate::trajectory::build(start, &segs, t.accel_mps2, t.start_time_s)
                .map_err(|(field, m)| c.err(f(&field), m))?
        }
        (None, None) => {
            return Err(c.err(f("waypoints_m"), "is required (or start_m with segments)"))
        }
    };
    let rotors = match &t.rotors {
        None => None,
        Some(v) => Some(validate_rotors(c, &f("rotors"), v)?),
    };
    Ok(Target {
        name: t.name.clone(),
        rcs_dbsm: t.rcs_dbsm,
        trajectory,
        rotors,
    })
}

/// `targets[i].rotors`: a preset name, or a table of the preset's keys
/// (each under `preset`'s value, the quadcopter's by default).
fn validate_rotors(c: &Ctx, field: &str, v: &toml::Value) -> Result<Rotors, ScenarioError> {
    let preset = |name: &str, at: String| {
        Rotors::preset(name).ok_or_else(|| {
            c.err(
                at,
                format!("unknown rotor preset `{name}` (known: quadcopter)"),
            )
        })
    };
    let table = match v {
        toml::Value::String(name) => return preset(name, field.to_string()),
        toml::Value::Table(t) => t,
        _ => return Err(c.err(field, "must be a preset name (\"quadcopter\") or a table")),
    };
    let key = |k: &str| format!("{field}.{k}");
    let mut r = match table.get("preset") {
        None => Rotors::QUADCOPTER,
        Some(toml::Value::String(name)) => preset(name, key("preset"))?,
        Some(_) => return Err(c.err(key("preset"), "must be a string")),
    };
    for (k, val) in table {
        let number = || -> Result<f64, ScenarioError> {
            match val {
                toml::Value::Float(x) => Ok(*x),
                toml::Value::Integer(i) => Ok(*i as f64),
                _ => Err(c.err(key(k), "must be a number")),
            }
        };
        let count = || -> Result<usize, ScenarioError> {
            match val {
                toml::Value::Integer(i) if *i >= 1 && *i <= 64 => Ok(*i as usize),
                _ => Err(c.err(key(k), "must be an integer from 1 to 64")),
            }
        };
        match k.as_str() {
            "preset" => {}
            "count" => r.count = count()?,
            "blades" => r.blades = count()?,
            "rpm" => r.rpm = c.positive(&key(k), number()?)?,
            "blade_length_m" => r.blade_length_m = c.positive(&key(k), number()?)?,
            "blade_rcs_dbsm" => r.blade_rcs_dbsm = c.finite(&key(k), number()?)?,
            "hub_radius_m" => {
                let h = c.finite(&key(k), number()?)?;
                if h < 0.0 {
                    return Err(c.err(key(k), format!("must not be negative, got {h}")));
                }
                r.hub_radius_m = h;
            }
            _ => {
                return Err(c.err(
                    key(k),
                    "unknown key (preset, count, blades, rpm, blade_length_m, \
                     blade_rcs_dbsm, hub_radius_m)",
                ))
            }
        }
    }
    Ok(r)
}

/// One segment: a flight leg (`to_m`, speed, one turn form) or a hold alone.
fn validate_segment(
    c: &Ctx,
    t: &RawTarget,
    sg: &RawSegment,
    sf: &dyn Fn(&str) -> String,
    inside: &dyn Fn(String, [f64; 3]) -> Result<Vec3, ScenarioError>,
) -> Result<Segment, ScenarioError> {
    if let Some(h) = sg.hold_s {
        c.positive(&sf("hold_s"), h)?;
        for (n, set) in [
            ("to_m", sg.to_m.is_some()),
            ("speed_mps", sg.speed_mps.is_some()),
            ("turn_radius_m", sg.turn_radius_m.is_some()),
            ("turn_rate_dps", sg.turn_rate_dps.is_some()),
        ] {
            if set {
                return Err(c.err(sf(n), "a hold segment has only hold_s"));
            }
        }
        return Ok(Segment::Hold { duration_s: h });
    }
    let Some(to) = sg.to_m else {
        return Err(c.err(sf("to_m"), "is required (or hold_s for a hover)"));
    };
    let to_m = inside(sf("to_m"), to)?;
    let speed_mps = match (sg.speed_mps, t.speed_mps) {
        (Some(v), _) => c.positive(&sf("speed_mps"), v)?,
        (None, Some(v)) => v,
        (None, None) => {
            return Err(c.err(
                sf("speed_mps"),
                "is required when the target has no speed_mps",
            ))
        }
    };
    let turn = match (sg.turn_radius_m, sg.turn_rate_dps) {
        (Some(_), Some(_)) => {
            return Err(c.err(
                sf("turn_rate_dps"),
                "write turn_radius_m or turn_rate_dps, not both",
            ))
        }
        (Some(r), None) => Some(Turn::RadiusM(c.positive(&sf("turn_radius_m"), r)?)),
        (None, Some(w)) => Some(Turn::RateDps(c.positive(&sf("turn_rate_dps"), w)?)),
        (None, None) => None,
    };
    Ok(Segment::Fly {
        to_m,
        speed_mps,
        turn,
    })
}

fn validate_channel(c: &Ctx, ch: &ChannelConfig) -> Result<(), ScenarioError> {
    c.positive(
        "channel.ground_relative_permittivity",
        ch.ground_relative_permittivity,
    )?;
    c.finite(
        "channel.ground_conductivity_s_per_m",
        ch.ground_conductivity_s_per_m,
    )?;
    if ch.ground_conductivity_s_per_m < 0.0 {
        return Err(c.err(
            "channel.ground_conductivity_s_per_m",
            "must not be negative",
        ));
    }
    if ch.polarization != "vertical" && ch.polarization != "horizontal" {
        return Err(c.err(
            "channel.polarization",
            format!(
                "must be `vertical` or `horizontal`, got `{}`",
                ch.polarization
            ),
        ));
    }
    for (i, s) in ch.scatterers.iter().enumerate() {
        c.vec3(&format!("channel.scatterers[{i}].position_m"), s.position_m)?;
        c.finite(&format!("channel.scatterers[{i}].rcs_dbsm"), s.rcs_dbsm)?;
    }
    for (f, v) in [
        (
            "channel.impairments.cfo_sigma_hz",
            ch.impairments.cfo_sigma_hz,
        ),
        (
            "channel.impairments.timing_sigma_s",
            ch.impairments.timing_sigma_s,
        ),
    ] {
        c.finite(f, v)?;
        if v < 0.0 {
            return Err(c.err(f, "must not be negative"));
        }
    }
    Ok(())
}

fn one_line(e: &toml::de::Error) -> String {
    let msg = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => format!("{msg} (at byte {})", span.start),
        None => msg,
    }
}
