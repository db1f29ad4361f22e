//! Pinning a child process to one CPU, for the one-core speed figures of
//! `isac results` (what `taskset -c CPU` does, without needing `taskset`).

use anyhow::{bail, Result};
use std::os::unix::process::CommandExt;

/// The lowest-numbered CPU this process is allowed to run on.
pub fn first_allowed_cpu() -> Result<usize> {
    // SAFETY: `set` is a plain bit set that sched_getaffinity fills in; its
    // size is passed with it.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let rc =
        unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) };
    if rc != 0 {
        bail!(
            "cannot read this process's CPU affinity: {}",
            std::io::Error::last_os_error()
        );
    }
    match (0..libc::CPU_SETSIZE as usize).find(|&c| unsafe { libc::CPU_ISSET(c, &set) }) {
        Some(c) => Ok(c),
        None => bail!("this process's CPU affinity names no CPU"),
    }
}

/// Make `cmd`'s process (and every thread it starts) run on `cpu` only.
pub fn pin_child_to(cmd: &mut std::process::Command, cpu: usize) {
    // SAFETY: the closure runs in the forked child before exec and calls only
    // sched_setaffinity on a stack value, which is async-signal-safe.
    unsafe {
        cmd.pre_exec(move || {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pinned child reports exactly one allowed CPU, the one asked for.
    #[test]
    fn a_pinned_child_sees_one_cpu() {
        let cpu = first_allowed_cpu().unwrap();
        let mut cmd = std::process::Command::new("grep");
        cmd.args(["^Cpus_allowed_list:", "/proc/self/status"]);
        pin_child_to(&mut cmd, cpu);
        let out = cmd.output().unwrap();
        assert!(out.status.success());
        let line = String::from_utf8(out.stdout).unwrap();
        assert_eq!(
            line.split_whitespace().nth(1),
            Some(cpu.to_string().as_str()),
            "{line}"
        );
    }
}
