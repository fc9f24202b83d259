//! The firmware (`tsmc-fw`) built for a board and started under `qemu-system-arm`, its
//! UART on a local TCP socket (the processor-in-the-loop run over it is
//! [`crate::run::pil`]).
//!
//! In lock step QEMU runs with `-icount shift=0`, so the guest's virtual clock advances
//! one nanosecond an instruction and the firmware's SysTick count of a step is a
//! repeatable instruction count: [`Board::instructions_per_tick`]. Free-running
//! ([`Qemu::start_free_running`], for real-time runs) it runs without instruction
//! counting: the guest's virtual clock is the host's clock, so the firmware's SysTick
//! keeps wall time and its watchdog and control timer run as on a board.

use std::io::Read;
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::Error;

/// The repository root (where `tsmc-fw/` and `.tools/` are).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// The board the firmware is built for, and the QEMU machine that models it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Board {
    /// QEMU's `mps2-an386`: a Cortex-M4F FPGA image, CMSDK UART0, SysTick at 25 MHz.
    #[default]
    Mps2,
    /// The STM32F405 of ODrive v3, as QEMU's `netduinoplus2` (STM32F405RG) models it:
    /// USART2 by interrupt, SysTick at 168 MHz.
    F405,
}

impl Board {
    /// Every board, in `--board` order.
    pub const ALL: [Board; 2] = [Board::Mps2, Board::F405];

    /// The name `--board` takes.
    pub fn name(self) -> &'static str {
        match self {
            Board::Mps2 => "mps2",
            Board::F405 => "f405",
        }
    }

    /// The board named `name` (`mps2` or `f405`).
    pub fn from_name(name: &str) -> Result<Board, Error> {
        Board::ALL
            .into_iter()
            .find(|b| b.name() == name)
            .ok_or_else(|| Error::Input {
                field: "board".into(),
                message: format!("`{name}` is not a board: use mps2 or f405"),
            })
    }

    /// The QEMU machine.
    pub fn machine(self) -> &'static str {
        match self {
            Board::Mps2 => "mps2-an386",
            Board::F405 => "netduinoplus2",
        }
    }

    /// SysTick ticks a microsecond of the firmware's clock (its core clock in MHz).
    pub fn ticks_per_us(self) -> u32 {
        match self {
            Board::Mps2 => 25,
            Board::F405 => 168,
        }
    }

    /// Instructions a SysTick tick under `-icount shift=0` (one instruction a
    /// nanosecond): 40 on mps2 (25 MHz), 1000/168 ≈ 5.95 on the F405 (168 MHz).
    pub fn instructions_per_tick(self) -> f64 {
        1000.0 / f64::from(self.ticks_per_us())
    }

    /// The `-serial` arguments that put the firmware's UART on `tcp`: mps2's UART0 is
    /// the first serial port; the F405 firmware uses USART2, QEMU's second.
    fn serial_args(self, tcp: &str) -> Vec<String> {
        match self {
            Board::Mps2 => vec!["-serial".into(), tcp.into()],
            Board::F405 => vec![
                "-serial".into(),
                "null".into(),
                "-serial".into(),
                tcp.into(),
            ],
        }
    }

    /// The cargo features of the firmware build for this board.
    fn features(self) -> &'static str {
        match self {
            Board::Mps2 => "mps2",
            Board::F405 => "f405,qemu",
        }
    }
}

/// Which controller model the firmware is built with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Firmware {
    /// The two-link model (28) of Section 4 (seven parameters): the default build.
    TwoLink,
    /// The generic planar chain of this many links (1 to 6; `3N` parameters):
    /// `--features planarN`.
    Planar(usize),
    /// A spatial chain (a URDF arm) of 6 or 7 joints ([`SPATIAL_JOINTS`]):
    /// `--features spatialN`, on the base set's `7N` slots (`9N` with friction) unless
    /// `full` (`10N`, `12N`), with the friction columns if `friction`.
    Spatial {
        /// Joints.
        joints: usize,
        /// The full parameter set instead of the base set (`full-set`).
        full: bool,
        /// The viscous and Coulomb columns (`friction`).
        friction: bool,
    },
}

/// The joint counts the firmware has spatial builds for.
pub const SPATIAL_JOINTS: [usize; 2] = [6, 7];

impl Firmware {
    /// The build's name: `two-link`, `planarN`, or `spatialN` with `-full` and
    /// `-friction` as they apply (e.g. `spatial7-full`).
    pub fn name(self) -> String {
        match self {
            Firmware::TwoLink => "two-link".into(),
            Firmware::Planar(n) => format!("planar{n}"),
            Firmware::Spatial {
                joints,
                full,
                friction,
            } => format!(
                "spatial{joints}{}{}",
                if full { "-full" } else { "" },
                if friction { "-friction" } else { "" }
            ),
        }
    }

    /// The build's cargo features beyond the board's.
    fn features(self) -> String {
        match self {
            Firmware::TwoLink => String::new(),
            Firmware::Planar(n) => format!(",planar{n}"),
            Firmware::Spatial {
                joints,
                full,
                friction,
            } => format!(
                ",spatial{joints}{}{}",
                if full { ",full-set" } else { "" },
                if friction { ",friction" } else { "" }
            ),
        }
    }

    /// The cargo profile of the build: `release` (opt-level 2) for the two-link arm and
    /// the chains of one and two links; `small` (opt-level "s") for the planar chains of
    /// three to six links, whose `3N`-parameter matrix code level 2 unrolls to 39 KB
    /// (three links) to 88 KB (six) of flash (measured on mps2), and for the spatial
    /// chains (level 2: 83 KB for six joints to 125 KB for seven with friction on the
    /// F405; "s": 42–44 KB).
    pub fn profile(self) -> &'static str {
        match self {
            Firmware::Planar(n) if n >= 3 => "small",
            Firmware::Spatial { .. } => "small",
            _ => "release",
        }
    }
}

/// The firmware ELF for `board` and `model`, built with `cargo build` in `tsmc-fw/`
/// (cargo reads `tsmc-fw/.cargo/config.toml` from the current directory, so it runs
/// there) and copied to `tsmc-fw/target/elf/<board>-<model>` (e.g. `f405-planar3`),
/// where every build stays next to the others. All builds share `tsmc-fw/target`, so
/// the dependencies are compiled once and a build already made costs a copy; a lock
/// file (`tsmc-fw/target/elf/.lock`) keeps builds of other processes and threads from
/// overwriting the ELF between its build and its copy.
pub fn build(board: Board, model: Firmware) -> Result<PathBuf, Error> {
    let dir = repo_root().join("tsmc-fw");
    match model {
        Firmware::Planar(links)
            if !(1..=crate::scenario::arm::MAX_PLANAR_LINKS).contains(&links) =>
        {
            return Err(Error::Firmware(format!(
                "no firmware build for a planar chain of {links} links (1 to {} are built)",
                crate::scenario::arm::MAX_PLANAR_LINKS
            )));
        }
        Firmware::Spatial { joints, .. } if !SPATIAL_JOINTS.contains(&joints) => {
            return Err(Error::Firmware(format!(
                "no firmware build for a spatial chain of {joints} joints (builds for {SPATIAL_JOINTS:?} joints)"
            )));
        }
        _ => {}
    }
    let features = format!("{}{}", board.features(), model.features());
    let target = dir.join("target");
    let elf_dir = target.join("elf");
    let fail = |what: &str, e: std::io::Error| {
        Error::Firmware(format!("{what} {}: {e}", elf_dir.display()))
    };
    std::fs::create_dir_all(&elf_dir).map_err(|e| fail("creating", e))?;
    let lock = std::fs::File::create(elf_dir.join(".lock")).map_err(|e| fail("locking", e))?;
    lock.lock().map_err(|e| fail("locking", e))?;
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["build", "--quiet", "--no-default-features"])
        .args(["--profile", model.profile()])
        .args(["--features", &features])
        .arg("--target-dir")
        .arg(&target)
        .current_dir(&dir)
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("RUSTFLAGS")
        .status()
        .map_err(|e| Error::Firmware(format!("cargo build in {}: {e}", dir.display())))?;
    if !status.success() {
        return Err(Error::Firmware(format!(
            "firmware build for {} ({}) failed in {} (are the thumbv7em-none-eabihf target and the flip-link linker installed? `rustup target add thumbv7em-none-eabihf`, `cargo install flip-link`)",
            board.name(),
            model.name(),
            dir.display()
        )));
    }
    let built = target
        .join("thumbv7em-none-eabihf")
        .join(model.profile())
        .join("tsmc-fw");
    let elf = elf_dir.join(format!("{}-{}", board.name(), model.name()));
    // through a temporary name: a QEMU of another thread may be reading `elf`
    let part = elf.with_extension("part");
    std::fs::copy(&built, &part).map_err(|e| fail("copying the ELF into", e))?;
    std::fs::rename(&part, &elf).map_err(|e| fail("copying the ELF into", e))?;
    Ok(elf)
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

/// Extra arguments for QEMU from `TSMC_QEMU_ARGS` (split at whitespace), for tracing a
/// run: e.g. `-d in_asm,exec,nochain -D qemu.log`, what `scripts/cycles.py` reads.
fn extra_args() -> Vec<String> {
    std::env::var("TSMC_QEMU_ARGS")
        .map(|a| a.split_whitespace().map(str::to_owned).collect())
        .unwrap_or_default()
}

/// A running QEMU with the firmware, and the socket to its UART.
pub struct Qemu {
    child: Child,
    /// The firmware's UART.
    pub stream: TcpStream,
}

impl Qemu {
    /// Starts `elf` on `board`'s machine with the firmware's UART connected to a socket
    /// this process listens on (`nodelay=on`, or every frame waits ~40 ms for Nagle),
    /// counting instructions (`-icount shift=0`: virtual time, for lock step).
    pub fn start(board: Board, elf: &Path) -> Result<Qemu, Error> {
        Qemu::launch(board, elf, &["-icount", "shift=0"])
    }

    /// As [`Qemu::start`], free-running: no instruction counting, so the guest's clock
    /// is the host's and the firmware keeps wall time (for real-time runs).
    pub fn start_free_running(board: Board, elf: &Path) -> Result<Qemu, Error> {
        Qemu::launch(board, elf, &[])
    }

    fn launch(board: Board, elf: &Path, clock: &[&str]) -> Result<Qemu, Error> {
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
                board.machine(),
                "-nographic",
                "-monitor",
                "none",
                "-no-reboot",
            ])
            .args(clock)
            .arg("-kernel")
            .arg(elf)
            .args(board.serial_args(&format!("tcp:127.0.0.1:{port},nodelay=on")))
            .args(extra_args())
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
