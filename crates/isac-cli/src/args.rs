//! Flag values parsed once, by clap, into the libraries' own types: a bad
//! value is refused at the command line, naming the flag and the choices.

use isac_pipeline::run::{C2Link, E2Link};
use isac_store::{StoreClock, StoreSpec};

/// `--e2`: how the E2 arrow of the one-thread run is carried.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum E2Arg {
    /// A function call (no E2AP).
    InProcess,
    /// E2AP over a loopback TCP socket (non-standard length framing), with e2.pcap.
    Tcp,
}

impl From<E2Arg> for E2Link {
    fn from(a: E2Arg) -> E2Link {
        match a {
            E2Arg::InProcess => E2Link::InProcess,
            E2Arg::Tcp => E2Link::Tcp,
        }
    }
}

/// `--links`: the E2 arrow of the staged chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LinksArg {
    /// E2AP over loopback TCP between an E2 node and the xApp.
    Real,
    /// A bounded in-process queue.
    InProcess,
}

impl From<LinksArg> for isac_pipeline::live::Links {
    fn from(a: LinksArg) -> Self {
        match a {
            LinksArg::Real => isac_pipeline::live::Links::Real,
            LinksArg::InProcess => isac_pipeline::live::Links::InProcess,
        }
    }
}

/// `--e2-transport`: the E2 endpoints' transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TransportArg {
    /// SCTP where the kernel offers it, else the TCP framing (said in one line).
    Auto,
    /// TCP with a non-standard 4-byte length framing.
    Tcp,
    /// SCTP, the standard (an error where the kernel lacks it).
    Sctp,
}

/// `isac replay --timeline`: the clock of publication and scoring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TimelineArg {
    /// The sensor's CPI cadence.
    Sensor,
    /// A wall clock (recorded, or dilated with --dilation).
    Wall,
}

/// `--c2`: `embedded`, `none` or HOST:PORT.
pub fn parse_c2(s: &str) -> Result<C2Link, String> {
    match s {
        "embedded" => Ok(C2Link::Embedded),
        "none" => Ok(C2Link::Off),
        addr if addr
            .rsplit_once(':')
            .is_some_and(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok()) =>
        {
            Ok(C2Link::External(addr.to_string()))
        }
        other => Err(format!(
            "`{other}` is neither `embedded`, `none` nor HOST:PORT"
        )),
    }
}

/// `--store`: `memory` or redis://HOST:PORT.
pub fn parse_store(s: &str) -> Result<StoreSpec, String> {
    StoreSpec::parse(s)
}

/// `--store-ttl-s`: a positive, finite number of seconds Redis can keep as
/// an expiry (see [`isac_store::check_ttl_s`]).
pub fn parse_store_ttl_s(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    isac_store::check_ttl_s(v)?;
    Ok(v)
}

/// `--store-timeout-s`: the Redis store's connect, read and write timeout,
/// more than 0 and at most 60 s.
pub fn parse_store_timeout_s(s: &str) -> Result<std::time::Duration, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if !(1e-3..=60.0).contains(&v) {
        return Err(format!(
            "--store-timeout-s: `{s}` must be between 0.001 and 60 seconds"
        ));
    }
    Ok(std::time::Duration::from_secs_f64(v))
}

/// `--store-clock`: `sensor` or `wall`.
pub fn parse_store_clock(s: &str) -> Result<StoreClock, String> {
    StoreClock::parse(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c2_targets_parse_and_bad_ones_say_why() {
        assert_eq!(parse_c2("embedded"), Ok(C2Link::Embedded));
        assert_eq!(parse_c2("none"), Ok(C2Link::Off));
        assert_eq!(
            parse_c2("127.0.0.1:5020"),
            Ok(C2Link::External("127.0.0.1:5020".into()))
        );
        for bad in ["nowhere", ":5020", "host:port", "host:70000"] {
            let e = parse_c2(bad).unwrap_err();
            assert!(e.contains(bad) && e.contains("HOST:PORT"), "{e}");
        }
    }

    #[test]
    fn store_ttls_are_checked_at_the_command_line() {
        assert_eq!(parse_store_ttl_s("5"), Ok(5.0));
        assert!(parse_store_ttl_s("soon").unwrap_err().contains("`soon`"));
        for bad in ["0", "-1", "nan", "inf", "1e308"] {
            // clap puts the flag in front ("invalid value '..' for '--store-ttl-s'");
            // the parser's own text says what a TTL must be.
            let e = parse_store_ttl_s(bad).unwrap_err();
            assert!(
                e.contains("is not a TTL") && e.contains("positive number of seconds"),
                "{bad}: {e}"
            );
        }
        assert_eq!(
            parse_store_timeout_s("0.5"),
            Ok(std::time::Duration::from_millis(500))
        );
        for bad in ["0", "-1", "nan", "61", "x"] {
            let e = parse_store_timeout_s(bad).unwrap_err();
            assert!(e.contains(&format!("`{bad}`")), "{bad}: {e}");
        }
    }
}
