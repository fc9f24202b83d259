//! Processor in the loop: the real firmware (`tsmc-fw`) under `qemu-system-arm`, its
//! UART on a local TCP socket, run in lock step like Embedded Coder's PIL: plant step,
//! measurement out, command back.
//!
//! QEMU runs with `-icount shift=0`, so the guest's virtual clock advances one nanosecond
//! an instruction and the firmware's SysTick count of a step (25 MHz, one tick per 40 ns)
//! is a repeatable instruction count: 40 instructions a tick.

use std::io::Read;
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use tsmc_core::SumOfSines;

use crate::arm::Arm;
use crate::link::LinkError;
use crate::runner::RunResult;
use crate::scenario::{ArmSpec, Precision, Scenario};
use crate::serial::SerialLink;

/// Instructions a SysTick tick under `-icount shift=0` (25 MHz SysTick, 1 ns an
/// instruction).
pub const INSTRUCTIONS_PER_TICK: u32 = 40;

/// The repository root (where `tsmc-fw/` and `.tools/` are).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Which controller model the firmware is built with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Firmware {
    /// The two-link model (28) of Section 4 (seven parameters): the default build.
    TwoLink,
    /// The generic planar model of the same arm (six parameters): `--features planar`,
    /// built into `tsmc-fw/target/planar` so that both builds can coexist.
    Planar,
}

/// The firmware ELF, built with `cargo build --release` in `tsmc-fw/` (cargo reads
/// `tsmc-fw/.cargo/config.toml` from the current directory, so it runs there).
pub fn build_firmware() -> Result<PathBuf, LinkError> {
    build(Firmware::TwoLink)
}

/// The firmware ELF for `which` model.
pub fn build(which: Firmware) -> Result<PathBuf, LinkError> {
    let dir = repo_root().join("tsmc-fw");
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["build", "--release", "--quiet"])
        .current_dir(&dir)
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("RUSTFLAGS");
    let target = match which {
        Firmware::TwoLink => dir.join("target"),
        Firmware::Planar => {
            cmd.args(["--features", "planar", "--target-dir", "target/planar"]);
            dir.join("target/planar")
        }
    };
    let status = cmd
        .status()
        .map_err(|e| LinkError(format!("cargo build in {}: {e}", dir.display())))?;
    if !status.success() {
        return Err(LinkError(format!(
            "firmware build failed in {} (is the thumbv7em-none-eabihf target installed? `rustup target add thumbv7em-none-eabihf`)",
            dir.display()
        )));
    }
    Ok(target.join("thumbv7em-none-eabihf/release/tsmc-fw"))
}

/// Runs `scenario` with its controller in the firmware under QEMU, in lock step: the
/// two-link arm on the default build, a planar two-link arm on the `planar` build. The
/// firmware is built for Section 4's reference trajectory and `f32`; other scenarios
/// are refused with the reason.
pub fn run_pil(
    scenario: &Scenario,
    progress: &indicatif::ProgressBar,
) -> Result<RunResult, LinkError> {
    run_pil_watched(scenario, &crate::runner::Watch::new(progress))
}

/// [`run_pil`] with a [`crate::runner::Watch`] (a deadline, a streamed trace).
pub fn run_pil_watched(
    scenario: &Scenario,
    watch: &crate::runner::Watch<'_>,
) -> Result<RunResult, LinkError> {
    if scenario.precision != Precision::F32 {
        return Err(LinkError(
            "the firmware runs f32: use --precision f32".into(),
        ));
    }
    if scenario.reference::<2>().ok() != Some(SumOfSines::section4()) {
        return Err(LinkError(
            "the firmware is built for Section 4's two-joint reference trajectory".into(),
        ));
    }
    match &scenario.arm {
        ArmSpec::TwoLink(a) => lock_step::<_, 7>(scenario, *a, Firmware::TwoLink, watch),
        ArmSpec::Planar(p) => {
            let arm = p
                .chain::<2>()
                .ok_or_else(|| LinkError("the planar firmware is built for two links".into()))?;
            lock_step::<_, 6>(scenario, arm, Firmware::Planar, watch)
        }
    }
}

fn lock_step<A: Arm<2, Q>, const Q: usize>(
    scenario: &Scenario,
    arm: A,
    which: Firmware,
    watch: &crate::runner::Watch<'_>,
) -> Result<RunResult, LinkError> {
    let progress = watch.progress;
    progress.set_message("building the firmware");
    let elf = build(which)?;
    let qemu = Qemu::start(&elf)?;
    let mut lc = scenario.link.clone();
    // lock step: the firmware's virtual clock runs with its instruction count, not with
    // the plant's time, so its watchdog is parked
    lc.watchdog_periods = u16::MAX;
    lc.telemetry_every = 1;
    let config = scenario.config::<f32, 2, Q>()?;
    let hello = crate::emulated::hello_of(&config, scenario.period, &lc);
    let stream = qemu
        .stream
        .try_clone()
        .map_err(|e| LinkError(e.to_string()))?;
    let mut link = SerialLink::<_, 2, Q>::new(stream, hello, Duration::from_secs(10))?
        .with_step_profile(INSTRUCTIONS_PER_TICK);
    progress.set_message("processor in the loop");
    let r = crate::runner::run_watched(scenario, arm, &mut link, watch)?;
    drop(qemu);
    Ok(r)
}

/// `qemu-system-arm`: `$TSMC_QEMU`, else `.tools/qemu-system-arm` (made by
/// `scripts/install-qemu.sh`), else the one on `PATH`.
pub fn qemu_binary() -> PathBuf {
    if let Some(p) = std::env::var_os("TSMC_QEMU") {
        return PathBuf::from(p);
    }
    let local = repo_root().join(".tools/qemu-system-arm");
    if local.exists() {
        return local;
    }
    PathBuf::from("qemu-system-arm")
}

/// A running QEMU with the firmware, and the socket to its UART0.
pub struct Qemu {
    child: Child,
    /// The firmware's UART.
    pub stream: TcpStream,
}

impl Qemu {
    /// Starts `elf` on `mps2-an386` with UART0 connected to a socket this process
    /// listens on (`nodelay=on`, or every frame waits ~40 ms for Nagle).
    pub fn start(elf: &Path) -> Result<Qemu, LinkError> {
        let listener =
            TcpListener::bind("127.0.0.1:0").map_err(|e| LinkError(format!("listen: {e}")))?;
        let port = listener
            .local_addr()
            .map_err(|e| LinkError(e.to_string()))?
            .port();
        let qemu = qemu_binary();
        let mut child = Command::new(&qemu)
            .args([
                "-M",
                "mps2-an386",
                "-nographic",
                "-monitor",
                "none",
                "-no-reboot",
                "-icount",
                "shift=0",
            ])
            .arg("-kernel")
            .arg(elf)
            .arg("-serial")
            .arg(format!("tcp:127.0.0.1:{port},nodelay=on"))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                LinkError(format!(
                    "{}: {e} (run scripts/install-qemu.sh, or set TSMC_QEMU)",
                    qemu.display()
                ))
            })?;
        listener
            .set_nonblocking(true)
            .map_err(|e| LinkError(e.to_string()))?;
        let deadline = Instant::now() + Duration::from_secs(20);
        let stream = loop {
            match listener.accept() {
                Ok((s, _)) => break s,
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    if let Ok(Some(status)) = child.try_wait() {
                        let mut err = String::new();
                        if let Some(mut e) = child.stderr.take() {
                            let _ = e.read_to_string(&mut err);
                        }
                        return Err(LinkError(format!("QEMU exited ({status}): {err}")));
                    }
                    if Instant::now() > deadline {
                        let _ = child.kill();
                        return Err(LinkError(
                            "QEMU did not connect its UART within 20 s".into(),
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) => return Err(LinkError(format!("accept: {e}"))),
            }
        };
        stream
            .set_nonblocking(false)
            .map_err(|e| LinkError(e.to_string()))?;
        stream
            .set_nodelay(true)
            .map_err(|e| LinkError(e.to_string()))?;
        stream
            .set_read_timeout(Some(Duration::from_millis(10)))
            .map_err(|e| LinkError(e.to_string()))?;
        Ok(Qemu { child, stream })
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
