//! The paper's published values, verbatim from the `\newcommand` macros near
//! the top of the seed `.tex` (`$\pm$` written as `±`). One entry per macro;
//! the comment says what it is. Reports look values up by macro name.

/// One published value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PaperValue {
    /// The macro name without the backslash.
    pub name: &'static str,
    /// Its text as printed.
    pub text: &'static str,
}

const fn v(name: &'static str, text: &'static str) -> PaperValue {
    PaperValue { name, text }
}

/// Every paper value the report tables use.
pub const PAPER: &[PaperValue] = &[
    // --- Table mt:basecmp: 2-D height-prior control vs 3-D elevation, N = 10 ---
    v("MTcampN", "10"),                     // \MTcampN: seeds per campaign arm
    v("MTbaseCov", "32.4 ± 8.8"),           // \MTbaseCov: coverage %, 2-D arm
    v("MTcovPooled", "41.5 ± 5.5"),         // \MTcovPooled: coverage %, 3-D arm
    v("MTpCov", "0.004"),                   // \MTpCov: sign-flip p, coverage
    v("MTbaseIdfOne", "0.233 ± 0.049"),     // \MTbaseIdfOne: IDF1, 2-D arm
    v("MTidfOne", "0.43 ± 0.04"),           // \MTidfOne: IDF1, 3-D arm
    v("MTpIdf", "0.002"),                   // \MTpIdf: sign-flip p, IDF1
    v("MTbaseRmse", "13.53 ± 0.75"),        // \MTbaseRmse: gated horizontal RMSE m, 2-D
    v("MTrmse", "9.23 ± 1.53"),             // \MTrmse: gated horizontal RMSE m, 3-D
    v("MTpRmse", "0.002"),                  // \MTpRmse: sign-flip p, gated RMSE
    v("MTbaseCservedGtGated", "5.1 ± 5.4"), // \MTbaseCservedGtGated: UAV-C served %, 2-D
    v("MTcservedGtGated", "18.0 ± 9.1"),    // \MTcservedGtGated: UAV-C served %, 3-D
    v("MTpCserved", "0.008"),               // \MTpCserved: sign-flip p, UAV-C served
    v("MTbasePrimaryRmse", "38.28 ± 4.60"), // \MTbasePrimaryRmse: primary-identity RMSE m, 2-D
    v("MTprimaryRmse", "32.33 ± 4.08"),     // \MTprimaryRmse: primary-identity RMSE m, 3-D
    v("MTpPrimary", "0.014"),               // \MTpPrimary: sign-flip p, primary RMSE
    v("MTbaseIdentifiers", "1.43 ± 0.42"),  // \MTbaseIdentifiers: identifiers/target, 2-D
    v("MTidentifiers", "1.30 ± 0.41"),      // \MTidentifiers: identifiers/target, 3-D
    v("MTpIdentifiers", "0.52"),            // \MTpIdentifiers: sign-flip p, identifiers
    v("MTbaseIdsw", "2.0 ± 1.0"),           // \MTbaseIdsw: identity switches, 2-D
    v("MTidsw", "3.0 ± 2.1"),               // \MTidsw: identity switches, 3-D
    v("MTpIdsw", "0.29"),                   // \MTpIdsw: sign-flip p, identity switches
    // --- Set level (sec. assoc:results text) ---
    v("MTgospa", "25.41 ± 1.19"),       // \MTgospa: GOSPA m
    v("MTgospaLoc", "8.43 ± 1.69"),     // \MTgospaLoc: GOSPA localisation m
    v("MTgospaMissed", "18.48 ± 0.89"), // \MTgospaMissed: GOSPA missed m
    v("MTgospaFalse", "12.11 ± 2.14"),  // \MTgospaFalse: GOSPA false m
    v("MTaPd", "83.7 ± 2.1"),           // \MTaPd: UAV-A availability %
    v("MTbPd", "72.7 ± 4.0"),           // \MTbPd: UAV-B availability %
    v("MTcPd", "53.7 ± 5.7"),           // \MTcPd: UAV-C availability %
    v("MTcontested", "73.7 ± 4.8"),     // \MTcontested: contested-cell %, with elevation
    v("MTcontestedNoEl", "87.1 ± 3.6"), // \MTcontestedNoEl: contested-cell %, no elevation
    v("MTrmseUngated", "35.54"),        // \MTrmseUngated: pooled RMSE m, gate removed, 3-D
    v("MTcovUngated", "74.7"),          // \MTcovUngated: coverage %, gate removed, 3-D
    // --- Table mt:kpi ---
    v("MTkpiLo", "1"),             // \MTkpiLo: study-range low end, m
    v("MTkpiHi", "10"),            // \MTkpiHi: study-range high end, m
    v("MTaPosRmse", "8.13"),       // \MTaPosRmse: UAV-A position RMSE m
    v("MTbPosRmse", "24.32"),      // \MTbPosRmse: UAV-B position RMSE m
    v("MTcPosRmse", "37.74"),      // \MTcPosRmse: UAV-C position RMSE m
    v("MTaltRmse", "8.92 ± 3.23"), // \MTaltRmse: altitude RMSE m
    // --- Table mt:tracking ---
    v("MTaRcs", "-8"),                  // \MTaRcs: UAV-A RCS dBsm
    v("MTbRcs", "-14"),                 // \MTbRcs: UAV-B RCS dBsm
    v("MTcRcs", "-20"),                 // \MTcRcs: UAV-C RCS dBsm
    v("MTaRangeRmse", "7.51 ± 3.16"),   // \MTaRangeRmse: UAV-A range RMSE m
    v("MTaCrossRmse", "3.13 ± 0.43"),   // \MTaCrossRmse: UAV-A cross-range RMSE m
    v("MTbRangeRmse", "17.21 ± 5.92"),  // \MTbRangeRmse: UAV-B range RMSE m
    v("MTbCrossRmse", "17.18 ± 23.17"), // \MTbCrossRmse: UAV-B cross-range RMSE m
    v("MTcRangeRmse", "20.45 ± 7.69"),  // \MTcRangeRmse: UAV-C range RMSE m
    v("MTcCrossRmse", "31.71 ± 10.33"), // \MTcCrossRmse: UAV-C cross-range RMSE m
    // --- Table mt:heading: baseline vs diagonal, Welch |t| ---
    v("MThdgBaseDaz", "29.5"), // \MThdgBaseDaz: A-B azimuth separation deg, baseline
    v("MThdgDiagDaz", "1.6"),  // \MThdgDiagDaz: same, diagonal
    v("MThdgBaseDel", "17.5"), // \MThdgBaseDel: A-B elevation separation deg, baseline
    v("MThdgDiagDel", "4.5"),  // \MThdgDiagDel: same, diagonal
    v("MThdgBaseAmb", "0.0"),  // \MThdgBaseAmb: neither-separated %, baseline
    v("MThdgDiagAmb", "74.6"), // \MThdgDiagAmb: same, diagonal
    v("MThdgBaseNotch", "9.5"), // \MThdgBaseNotch: UAV-B notch occupancy %, baseline
    v("MThdgDiagNotch", "15.9"), // \MThdgDiagNotch: same, diagonal
    v("MThdgBaseReport", "90.5"), // \MThdgBaseReport: UAV-B reportable %, baseline
    v("MThdgDiagReport", "84.1"), // \MThdgDiagReport: same, diagonal
    v("MThcContestedBase", "73.74"), // \MThcContestedBase: contested %, baseline
    v("MThcContestedDiag", "97.45"), // \MThcContestedDiag: contested %, diagonal
    v("MThcContestedT", "14.3"), // \MThcContestedT: Welch |t|, contested
    v("MThcPdABase", "83.71"), // \MThcPdABase: UAV-A availability %, baseline
    v("MThcPdADiag", "77.93"), // \MThcPdADiag: UAV-A availability %, diagonal
    v("MThcPdAT", "3.5"),      // \MThcPdAT: Welch |t|, UAV-A availability
    v("MThcPdBBase", "72.69"), // \MThcPdBBase: UAV-B availability %, baseline
    v("MThcPdBDiag", "65.25"), // \MThcPdBDiag: UAV-B availability %, diagonal
    v("MThcPdBT", "4.5"),      // \MThcPdBT: Welch |t|, UAV-B availability
    v("MThcPdCBase", "53.73"), // \MThcPdCBase: UAV-C availability %, baseline
    v("MThcPdCDiag", "46.94"), // \MThcPdCDiag: UAV-C availability %, diagonal
    v("MThcPdCT", "2.4"),      // \MThcPdCT: Welch |t|, UAV-C availability
    v("MThcIdfBase", "0.43"),  // \MThcIdfBase: IDF1, baseline
    v("MThcIdfDiag", "0.42"),  // \MThcIdfDiag: IDF1, diagonal
    v("MThcIdfT", "0.8"),      // \MThcIdfT: Welch |t|, IDF1
    v("MThcGospaBase", "25.41"), // \MThcGospaBase: GOSPA m, baseline
    v("MThcGospaDiag", "24.59"), // \MThcGospaDiag: GOSPA m, diagonal
    v("MThcGospaT", "1.4"),    // \MThcGospaT: Welch |t|, GOSPA
    v("MThcIdsBase", "1.30"),  // \MThcIdsBase: identifiers/target, baseline
    v("MThcIdsDiag", "2.30"),  // \MThcIdsDiag: identifiers/target, diagonal
    v("MThcIdsT", "5.8"),      // \MThcIdsT: Welch |t|, identifiers
    v("MThcIdswBase", "3.00"), // \MThcIdswBase: identity switches, baseline
    v("MThcIdswDiag", "8.60"), // \MThcIdswDiag: identity switches, diagonal
    v("MThcIdswT", "4.7"),     // \MThcIdswT: Welch |t|, identity switches
    // --- Table cadence: wall clock vs sensor timeline ---
    v("MTceilingWall", "38.0"), // \MTceilingWall: coverage ceiling %, wall clock
    v("MTceilingSim", "100"),   // \MTceilingSim: coverage ceiling %, sensor timeline
    v("MTcovWall", "14.6"),     // \MTcovWall: coverage %, wall clock
    v("MTcovSim", "41.5"),      // \MTcovSim: coverage %, sensor timeline
    v("MTfmWall", "70.1"),      // \MTfmWall: fragmentations per transit, wall
    v("MTfmSim", "4.3"),        // \MTfmSim: fragmentations per transit, sensor
    v("MTidfWall", "0.21"),     // \MTidfWall: IDF1, wall
    v("MTidfSim", "0.44"),      // \MTidfSim: IDF1, sensor
    v("MTprimaryWall", "31.52"), // \MTprimaryWall: primary-identity RMSE m, wall
    v("MTprimarySim", "32.33"), // \MTprimarySim: primary-identity RMSE m, sensor
    v("MTrmseWall", "9.22"),    // \MTrmseWall: horizontal RMSE m, wall
    v("MTrmseSim", "9.23"),     // \MTrmseSim: horizontal RMSE m, sensor
    v("MTidsPerTgtWall", "1.33"), // \MTidsPerTgtWall: identifiers/target, wall
    v("MTidsPerTgtSim", "1.30"), // \MTidsPerTgtSim: identifiers/target, sensor
    v("MTmotaWall", "0 / 10 / 20"), // \MTmotaWall: mostly/partly/lost over 30 target-runs, wall
    v("MTmotaSim", "9 / 9 / 12"), // \MTmotaSim: same, sensor
    v("MTgospaMissedWall", "22.39"), // \MTgospaMissedWall: GOSPA missed m, wall
    v("MTgospaMissedSim", "18.48"), // \MTgospaMissedSim: GOSPA missed m, sensor
    v("MTgospaLocWall", "3.01"), // \MTgospaLocWall: GOSPA localisation m, wall
    v("MTgospaLocSim", "8.43"), // \MTgospaLocSim: GOSPA localisation m, sensor
    v("MTgospaFalseWall", "4.18"), // \MTgospaFalseWall: GOSPA false m, wall
    v("MTgospaFalseSim", "12.11"), // \MTgospaFalseSim: GOSPA false m, sensor
    // --- Table mt:altitude ---
    v("MTaEl", "23.3"),    // \MTaEl: UAV-A elevation deg
    v("MTbEl", "40.7"),    // \MTbEl: UAV-B elevation deg
    v("MTcEl", "8.2"),     // \MTcEl: UAV-C elevation deg
    v("MTaZbias", "-0.2"), // \MTaZbias: UAV-A altitude bias m
    v("MTbZbias", "+0.5"), // \MTbZbias: UAV-B altitude bias m
    v("MTcZbias", "+5.8"), // \MTcZbias: UAV-C altitude bias m
    v("MTaZsd", "7.8"),    // \MTaZsd: UAV-A altitude SD m
    v("MTbZsd", "34.7"),   // \MTbZsd: UAV-B altitude SD m
    v("MTcZsd", "22.4"),   // \MTcZsd: UAV-C altitude SD m
    v("MTaZin", "100"),    // \MTaZin: UAV-A within 1 sigma %
    v("MTbZin", "80"),     // \MTbZin: UAV-B within 1 sigma %
    v("MTcZin", "74"),     // \MTcZin: UAV-C within 1 sigma %
    v("MTaZsupp", "21"),   // \MTaZsupp: UAV-A altitude suppressed %
    v("MTbZsupp", "3"),    // \MTbZsupp: UAV-B altitude suppressed %
    v("MTcZsupp", "67"),   // \MTcZsupp: UAV-C altitude suppressed %
    // --- sec. assoc:ablation, reference heading, N = 10 paired ---
    v("MTjpdaStraightCovPda", "41.54"), // \MTjpdaStraightCovPda: coverage %, PDA
    v("MTjpdaStraightCovJpda", "49.89"), // \MTjpdaStraightCovJpda: coverage %, JPDA
    v("MTjpdaStraightCovP", "0.027"),   // \MTjpdaStraightCovP: sign-flip p, coverage
    v("MTjpdaStraightIdswPda", "3.00"), // \MTjpdaStraightIdswPda: identity switches, PDA
    v("MTjpdaStraightIdswJpda", "2.30"), // \MTjpdaStraightIdswJpda: identity switches, JPDA
    v("MTjpdaStraightIdswP", "0.656"),  // \MTjpdaStraightIdswP: sign-flip p, switches
    v("MTjpdaStraightIdsPda", "1.30"),  // \MTjpdaStraightIdsPda: identifiers/target, PDA
    v("MTjpdaStraightIdsJpda", "1.40"), // \MTjpdaStraightIdsJpda: identifiers/target, JPDA
    v("MTjpdaStraightIdsP", "0.719"),   // \MTjpdaStraightIdsP: sign-flip p, identifiers
    v("MTjpdaStraightGospaP", "1.000"), // \MTjpdaStraightGospaP: sign-flip p, total GOSPA
    v("MTjpdaStraightGospaLocPda", "8.43"), // \MTjpdaStraightGospaLocPda: GOSPA localisation m, PDA
    v("MTjpdaStraightGospaLocJpda", "11.06"), // \MTjpdaStraightGospaLocJpda: GOSPA localisation m, JPDA
    v("MTjpdaStraightGospaLocP", "0.002"),    // \MTjpdaStraightGospaLocP: sign-flip p, localisation
    v("MTbgStraightCovKtwo", "41.54"), // \MTbgStraightCovKtwo: coverage %, inhibition 2x gate
    v("MTbgStraightCovKfour", "39.37"), // \MTbgStraightCovKfour: coverage %, 4x gate
    v("MTbgStraightCovP", "0.062"),    // \MTbgStraightCovP: sign-flip p, coverage
    v("MTbgStraightIdsKtwo", "1.30"),  // \MTbgStraightIdsKtwo: identifiers/target, 2x
    v("MTbgStraightIdsKfour", "1.00"), // \MTbgStraightIdsKfour: identifiers/target, 4x
    v("MTbgStraightIdsP", "0.062"),    // \MTbgStraightIdsP: sign-flip p, identifiers
    v("MTbgStraightGospaFalseKtwo", "12.11"), // \MTbgStraightGospaFalseKtwo: GOSPA false m, 2x
    v("MTbgStraightGospaFalseKfour", "8.52"), // \MTbgStraightGospaFalseKfour: GOSPA false m, 4x
    v("MTbgStraightGospaFalseP", "0.004"), // \MTbgStraightGospaFalseP: sign-flip p, false term
];

/// The printed text of a macro, or `"—"` when the paper gives none.
pub fn paper(name: &str) -> &'static str {
    PAPER
        .iter()
        .find(|p| p.name == name)
        .map_or("—", |p| p.text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_lookups_work() {
        let mut names: Vec<&str> = PAPER.iter().map(|p| p.name).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(n, names.len());
        assert_eq!(paper("MTgospa"), "25.41 ± 1.19");
        assert_eq!(paper("MTnothing"), "—");
    }
}
