//! The firmware (`tsmc-fw`) built and started under `qemu-system-arm`, its UART on a
//! local TCP socket (the processor-in-the-loop run over it is [`crate::run::pil`]).
//!
//! QEMU runs with `-icount shift=0`, so the guest's virtual clock advances one nanosecond
//! an instruction and the firmware's SysTick count of a step (25 MHz, one tick per 40 ns)
//! is a repeatable instruction count: 40 instructions a tick.

use std::io::Read;
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::Error;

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
pub fn build_firmware() -> Result<PathBuf, Error> {
    build(Firmware::TwoLink)
}

/// The firmware ELF for `which` model.
pub fn build(which: Firmware) -> Result<PathBuf, Error> {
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
        .map_err(|e| Error::Firmware(format!("cargo build in {}: {e}", dir.display())))?;
    if !status.success() {
        return Err(Error::Firmware(format!(
            "firmware build failed in {} (is the thumbv7em-none-eabihf target installed? `rustup target add thumbv7em-none-eabihf`)",
            dir.display()
        )));
    }
    Ok(target.join("thumbv7em-none-eabihf/release/tsmc-fw"))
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
    pub fn start(elf: &Path) -> Result<Qemu, Error> {
        let listener = TcpListener::bind("127.0.0.1:0")
            .map_err(|e| Error::Firmware(format!("listen: {e}")))?;
        let port = listener
            .local_addr()
            .map_err(|e| Error::Firmware(e.to_string()))?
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
                Error::Firmware(format!(
                    "{}: {e} (run scripts/install-qemu.sh, or set TSMC_QEMU)",
                    qemu.display()
                ))
            })?;
        listener
            .set_nonblocking(true)
            .map_err(|e| Error::Firmware(e.to_string()))?;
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
                        return Err(Error::Firmware(format!("QEMU exited ({status}): {err}")));
                    }
                    if Instant::now() > deadline {
                        let _ = child.kill();
                        return Err(Error::Firmware(
                            "QEMU did not connect its UART within 20 s".into(),
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) => return Err(Error::Firmware(format!("accept: {e}"))),
            }
        };
        stream
            .set_nonblocking(false)
            .map_err(|e| Error::Firmware(e.to_string()))?;
        stream
            .set_nodelay(true)
            .map_err(|e| Error::Firmware(e.to_string()))?;
        stream
            .set_read_timeout(Some(Duration::from_millis(10)))
            .map_err(|e| Error::Firmware(e.to_string()))?;
        Ok(Qemu { child, stream })
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
