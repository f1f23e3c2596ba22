//! The exported geometry run in LinuxCNC itself, judged by where the true machine's tool goes.
//! LinuxCNC 2.9's `hexapod-sim` sample configuration (from the `linuxcnc-uspace` package, which
//! CI installs) is set up headless in mm (`DISPLAY = linuxcncrsh`, the GUI-only lines dropped),
//! with `hexacal export --format linuxcnc --tool T`'s `setp` lines as its kinematics, its home
//! offsets in the joints and its home pose in `[TRAJ]`, for the reference tool and a 250 mm
//! one. Driven over linuxcncrsh it homes, then goes to tilted poses across the workspace. Its
//! motor positions (read from HAL) are then run on the *true* machine of the simulated study
//! (its strut lengths at the home switches plus the motors' travel): the tip it reaches must be
//! where the identified model says it would be (to 0.5 µm), and as close to the commanded pose
//! with the long tool as with the reference tool. The joint positions must also equal the
//! exported geometry's strut lengths (1e-5 mm).

mod common;

use common::{REFERENCE_TOOL_POSES, for_longer_tool, hexacal_ok, identification_to_export};
use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use hexacal::measurement::scenario::Scenario;
use hexacal::model::kinematics::inverse;
use hexacal::model::{KinematicParams, Machine, Pose, StrutModel};

const SAMPLE: &str = "/usr/share/doc/linuxcnc/examples/sample-configs/sim/axis/vismach/hexapod-sim";
const PORT: u16 = 5007;

/// The sample INI made headless and metric, with each joint homed at `home_offsets` and the
/// control point there at `home_pose` (`[TRAJ] HOME`).
fn headless_ini(sample: &str, home_pose: &str, home_offsets: &[f64]) -> String {
    let mut out = String::new();
    let mut joint: Option<usize> = None;
    for line in sample.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            joint = t
                .strip_prefix("[JOINT_")
                .and_then(|r| r.strip_suffix(']'))
                .and_then(|n| n.parse().ok());
        }
        let key = t.split('=').next().unwrap_or("").trim();
        let value = match key {
            "PYVCP" | "POSTGUI_HALFILE" | "INTRO_GRAPHIC" | "INTRO_TIME" => continue,
            "HALCMD" if t.contains("hexagui") => continue,
            "DISPLAY" => "linuxcncrsh".to_string(),
            "LINEAR_UNITS" => "mm".into(),
            "RS274NGC_STARTUP_CODE" => "G21 G10l2P0 x0 y0 z0 a0 b0 c0".into(),
            "HOME" if joint.is_none() => home_pose.to_string(),
            "HOME" | "HOME_OFFSET" => match joint.and_then(|j| home_offsets.get(j)) {
                Some(v) => format!("{v:.6}"),
                None => continue,
            },
            "MIN_LIMIT" if joint.is_some() => "100.0".into(),
            "MAX_LIMIT" if joint.is_some() => "2000.0".into(),
            "MAX_VELOCITY" | "MAX_LINEAR_VELOCITY" | "DEFAULT_LINEAR_VELOCITY" => "500.0".into(),
            "MAX_ACCELERATION" | "MAX_LINEAR_ACCELERATION" | "DEFAULT_LINEAR_ACCELERATION" => {
                "5000.0".into()
            }
            _ => {
                out.push_str(line);
                out.push('\n');
                continue;
            }
        };
        out.push_str(&format!("{key} = {value}\n"));
    }
    out
}

struct Shell {
    reader: BufReader<TcpStream>,
    writer: TcpStream,
}

impl Shell {
    fn connect() -> Self {
        let started = Instant::now();
        loop {
            if let Ok(s) = TcpStream::connect(("127.0.0.1", PORT)) {
                s.set_read_timeout(Some(Duration::from_secs(60)))
                    .expect("timeout");
                let writer = s.try_clone().expect("clone");
                return Self {
                    reader: BufReader::new(s),
                    writer,
                };
            }
            assert!(
                started.elapsed() < Duration::from_secs(90),
                "linuxcncrsh never listened"
            );
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    fn send(&mut self, command: &str) -> String {
        self.writer
            .write_all(format!("{command}\r\n").as_bytes())
            .expect("send");
        let mut line = String::new();
        self.reader.read_line(&mut line).expect("reply");
        line.trim().to_string()
    }

    fn ok(&mut self, command: &str) {
        let reply = self.send(command);
        assert!(
            reply.ends_with("ACK") && !reply.ends_with("NAK"),
            "{command}: {reply}"
        );
    }

    /// `command`'s numbers once they are within `tolerance` of `expected` (the feedback may
    /// trail the command by a servo period or two), or the last reading after five seconds.
    fn settled(&mut self, command: &str, tag: &str, expected: &[f64], tolerance: f64) -> Vec<f64> {
        let started = Instant::now();
        loop {
            let got = self.numbers(command, tag);
            let near = got.len() >= expected.len()
                && got
                    .iter()
                    .zip(expected)
                    .all(|(g, e)| (g - e).abs() < tolerance);
            if near || started.elapsed() > Duration::from_secs(5) {
                return got;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn numbers(&mut self, command: &str, tag: &str) -> Vec<f64> {
        let reply = self.send(command);
        let rest = reply
            .strip_prefix(tag)
            .unwrap_or_else(|| panic!("{command}: {reply}"));
        rest.split_whitespace()
            .map(|v| v.parse().expect("number"))
            .collect()
    }
}

/// What one LinuxCNC session gave: the motor positions at each commanded pose.
struct Session {
    commanded: Vec<[f64; 6]>,
    motors: Vec<[f64; 6]>,
}

#[test]
fn the_exported_configuration_puts_the_true_machines_tool_where_it_was_commanded_for_every_tool() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    identification_to_export(d);
    let machine = Machine::builtin();
    let scenario = Scenario::builtin();
    let identified = KinematicParams::load(&d.join("id.toml")).expect("params");
    let reference = machine.workspace.reference_tool_mm;
    // The true machine's struts at their home switches: what the nominal controller homes them
    // to (the design length at home), plus how much longer they really are.
    let design_home = inverse(&machine.geometry(reference), &machine.home);
    let mut worst = Vec::new();
    for tool in [reference, 250.0] {
        let session = run_linuxcnc(d, &machine, &identified, tool);
        let truth = StrutModel::real(&machine, tool, &scenario.truth, &scenario.platform_errors);
        let controller = StrutModel::new(&machine, tool, &identified);
        let mut tool_worst: f64 = 0.0;
        for (pose, motors) in session.commanded.iter().zip(&session.motors) {
            let commanded = Pose::from_array(*pose);
            // `realise` adds the true ΔL to what it is given: the nominal lengths at the switch.
            let lengths: [f64; 6] = std::array::from_fn(|i| design_home[i] + motors[i]);
            let tip = truth
                .realise(&lengths, &commanded)
                .expect("the true machine reaches it")
                .pose
                .position;
            let predicted = truth
                .realise(&controller.command(&commanded), &commanded)
                .expect("predicted")
                .pose
                .position;
            assert!(
                (tip - predicted).norm() < 5e-4,
                "tool {tool} mm, {pose:?}: the true machine's tip is {:.4} µm from where the identified model puts it",
                (tip - predicted).norm() * 1e3
            );
            tool_worst = tool_worst.max((tip - commanded.position).norm());
        }
        eprintln!(
            "tool {tool} mm: the true machine's tip is at most {:.1} µm from the commanded pose",
            tool_worst * 1e3
        );
        worst.push(tool_worst);
    }
    // The calibration's own error (mostly the blind common Z), about 0.1 mm here, not the
    // 150 mm that home offsets taken at the long tool's home pose gave.
    assert!(worst[0] < 0.5, "reference tool: {:.1} µm", worst[0] * 1e3);
    assert!(
        worst[1] <= 1.2 * worst[0],
        "250 mm tool {:.1} µm against the reference tool's {:.1} µm",
        worst[1] * 1e3,
        worst[0] * 1e3
    );
}

/// The `[TRAJ] HOME` and `HOME_OFFSET` lines of an export.
fn homing_of(hal: &str) -> (String, Vec<f64>) {
    let home = hal
        .lines()
        .find_map(|l| l.strip_prefix("# [TRAJ] HOME = "))
        .unwrap_or_else(|| panic!("no [TRAJ] HOME in\n{hal}"))
        .to_string();
    let offsets: Vec<f64> = hal
        .lines()
        .filter_map(|l| l.strip_prefix("# HOME_OFFSET = "))
        .map(|v| v.parse().expect("home offset"))
        .collect();
    assert_eq!(offsets.len(), 6, "{hal}");
    (home, offsets)
}

/// Exports the identification for `tool`, runs it in LinuxCNC, homes, and commands the
/// reference tool's poses (lowered by the tool's extra length), checking the joints against the exported geometry.
fn run_linuxcnc(d: &Path, machine: &Machine, identified: &KinematicParams, tool: f64) -> Session {
    let tool_arg = format!("{tool}");
    let hal = hexacal_ok(
        &[
            "export", "--params", "id.toml", "--format", "linuxcnc", "--tool", &tool_arg,
        ],
        d,
    );
    let (home_pose, home_offsets) = homing_of(&hal);
    // The configuration.
    let config = d.join(format!("config-{tool}"));
    std::fs::create_dir_all(config.join("remap_subs")).expect("mkdir");
    let sample = std::fs::read_to_string(Path::new(SAMPLE).join("hexapod.ini")).expect(
        "LinuxCNC's hexapod-sim sample (apt-get install --no-install-recommends linuxcnc-uspace)",
    );
    std::fs::write(
        config.join("hexapod.ini"),
        headless_ini(&sample, &home_pose, &home_offsets),
    )
    .expect("ini");
    std::fs::write(
        config.join("kinematics.hal"),
        format!("{hal}net tool-offset genhexkins.tool-offset motion.tooloffset.z\n"),
    )
    .expect("hal");
    for e in std::fs::read_dir(Path::new(SAMPLE).join("remap_subs")).expect("remaps") {
        let e = e.expect("entry");
        std::fs::copy(e.path(), config.join("remap_subs").join(e.file_name())).expect("copy");
    }
    // rtapi_app runs as an unprivileged user when started as root: its socket must be in a
    // folder that user can write.
    let fifo = d.join("fifo");
    std::fs::create_dir_all(&fifo).expect("fifo dir");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        for p in [d, fifo.as_path()] {
            std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o777)).expect("chmod");
        }
    }
    let log_path = d.join(format!("linuxcnc-{tool}.log"));
    let log = std::fs::File::create(&log_path).expect("log");
    let linuxcnc = Command::new("linuxcnc")
        .arg("-r")
        .arg("hexapod.ini")
        .current_dir(&config)
        .env("RTAPI_UID", "65534")
        .env("RTAPI_FIFO_PATH", fifo.join("rtapi"))
        .env_remove("DISPLAY")
        .stdin(Stdio::null())
        .stdout(log.try_clone().expect("log"))
        .stderr(log)
        // A group of its own, which every process the script starts joins (see `Group`).
        .process_group(0)
        .spawn()
        .expect("linuxcnc (apt-get install --no-install-recommends linuxcnc-uspace)");
    let mut linuxcnc = Group(linuxcnc);
    let g = identified.apply_to(&machine.geometry(tool));
    let lower = tool - machine.workspace.reference_tool_mm;
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut sh = Shell::connect();
        assert!(sh.send("hello EMC hexacal 1.0").starts_with("HELLO ACK"));
        sh.send("set echo off");
        sh.ok("set verbose on");
        sh.ok("set enable EMCTOO");
        sh.ok("set estop off");
        sh.ok("set machine on");
        sh.ok("set mode manual");
        sh.ok("set home -1");
        let started = Instant::now();
        while sh.send("get joint_homed") != "JOINT_HOMED YES YES YES YES YES YES" {
            assert!(started.elapsed() < Duration::from_secs(30), "never homed");
            std::thread::sleep(Duration::from_millis(200));
        }
        // Homed: each joint at its exported home offset.
        let at_home = sh.settled("get joint_pos", "JOINT_POS", &home_offsets, 1e-5);
        for (j, h) in at_home.iter().zip(&home_offsets) {
            assert!((j - h).abs() < 1e-5, "{at_home:?} vs {home_offsets:?}");
        }
        sh.ok("set mode mdi");
        let mut session = Session {
            commanded: Vec::new(),
            motors: Vec::new(),
        };
        for reference_pose in REFERENCE_TOOL_POSES {
            let pose = for_longer_tool(reference_pose, lower).to_array();
            sh.ok(&format!(
                "set mdi G0 X{} Y{} Z{} A{} B{} C{}",
                pose[0], pose[1], pose[2], pose[3], pose[4], pose[5]
            ));
            sh.ok("set wait done");
            let expected = inverse(&g, &Pose::from_array(pose));
            let joints = sh.settled("get joint_pos", "JOINT_POS", &expected, 1e-5);
            for i in 0..6 {
                assert!(
                    (joints[i] - expected[i]).abs() < 1e-5,
                    "tool {tool}, {pose:?}: joint {i} {} vs {}",
                    joints[i],
                    expected[i]
                );
            }
            let at = sh.settled("get abs_act_pos", "ABS_ACT_POS", &pose, 1e-5);
            for k in 0..6 {
                assert!((at[k] - pose[k]).abs() < 1e-5, "{pose:?}: {at:?}");
            }
            session.commanded.push(pose);
            session.motors.push(std::array::from_fn(|i| {
                hal_float(&fifo, &format!("joint.{i}.motor-pos-fb"))
            }));
        }
        sh.send("shutdown");
        session
    }));
    // LinuxCNC ends itself after `shutdown`; if the session failed, it is stopped at once.
    let started = Instant::now();
    let status = loop {
        if result.is_err() {
            break None;
        }
        if let Some(s) = linuxcnc.0.try_wait().expect("wait") {
            break Some(s);
        }
        if started.elapsed() > Duration::from_secs(60) {
            break None;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    // Whatever of it is still running (all of it when the session failed) is stopped before
    // the verdict, so that no realtime, task or shell outlives the test.
    linuxcnc.stop();
    let log = std::fs::read_to_string(&log_path).unwrap_or_default();
    let session = match result {
        Ok(s) => s,
        Err(e) => panic!("{e:?}\nLinuxCNC's log:\n{log}"),
    };
    assert!(
        status.is_some_and(|s| s.success()),
        "LinuxCNC did not end cleanly:\n{log}"
    );
    session
}

/// A HAL pin's value, read with `halcmd` from the running session.
fn hal_float(fifo: &Path, pin: &str) -> f64 {
    let out = Command::new("halcmd")
        .args(["-s", "getp", pin])
        .env("RTAPI_FIFO_PATH", fifo.join("rtapi"))
        .output()
        .expect("halcmd");
    let text = String::from_utf8_lossy(&out.stdout);
    text.trim().parse().unwrap_or_else(|_| {
        panic!(
            "halcmd getp {pin}: {text} {}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// The `linuxcnc` script and every process it started (the realtime, the task, the I/O, the
/// shell), which share the group the script leads. Stopping the script alone would leave them
/// running, and the next run would talk to their shell. Stopped when dropped too, so that a
/// panic anywhere leaves nothing behind.
struct Group(Child);

impl Group {
    /// Asks the whole group to end (the script cleans up on SIGTERM), waits up to 15 s for
    /// every member to be gone, then kills what is left.
    fn stop(&mut self) {
        let group = self.0.id() as libc::pid_t;
        // SAFETY: plain system calls on the group this test created. Its id is the script's
        // pid, which no other group can take while a member lives; once none does, the calls
        // find no group and do nothing.
        let signal = |sig| unsafe { libc::kill(-group, sig) };
        signal(libc::SIGTERM);
        let started = Instant::now();
        loop {
            // Reaped as soon as it ends, so that only live members answer the probe.
            let _ = self.0.try_wait();
            if signal(0) != 0 || started.elapsed() > Duration::from_secs(15) {
                break;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        signal(libc::SIGKILL);
        let _ = self.0.wait();
    }
}

impl Drop for Group {
    fn drop(&mut self) {
        if self.0.try_wait().ok().flatten().is_none() {
            self.stop();
        }
    }
}
