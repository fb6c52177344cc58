//! `docs/batch/slurm-array.sh` really run: a one-node Slurm cluster (munged, slurmctld, slurmd)
//! started for this test alone, everything (configuration, state, spool, logs, the munge key and
//! socket) in a temporary folder, no system service; the script submitted as users submit it, with
//! `sbatch --wait`; every frame written exactly once across the array's eight manifests; a
//! resubmission that writes nothing again. The daemons are stopped by their pid when the test ends,
//! passed or failed ([`Cluster`]'s `Drop`).
//!
//! Slurm that does not start fails the test, naming the daemon and showing its log: this is no
//! optional test. `scripts/setup.sh` installs the Debian packages (`slurmctld`, `slurmd`,
//! `slurm-client`, `munge`).
//!
//! The script asks each task for 4 CPUs and 4G; this machine may have 2 cores, so the submission
//! overrides that on the command line (`--cpus-per-task=1 --mem=1G`), as a user of a small cluster
//! would, and the script is used unchanged.

use std::collections::{BTreeMap, BTreeSet};
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Frames of the sweep: more than the array's 8 tasks, so that some shards render two.
const FRAMES: usize = 12;
/// Array tasks in `docs/batch/slurm-array.sh` (`--array=0-7`).
const TASKS: usize = 8;
/// How long the daemons may take to bring the node up.
const START_TIMEOUT: Duration = Duration::from_secs(120);
/// How long one `sbatch --wait` may take (8 tasks, 2 at a time, a few seconds each).
const JOB_TIMEOUT: Duration = Duration::from_secs(600);

/// A Debian binary the test needs, by its full path so that a missing package is named clearly.
fn tool(path: &str) -> PathBuf {
    let path = PathBuf::from(path);
    assert!(
        path.exists(),
        "{} is missing: Slurm and munge are not installed (bash scripts/setup.sh installs \
         slurmctld, slurmd, slurm-client and munge)",
        path.display()
    );
    path
}

/// Two TCP ports free right now, for slurmctld and slurmd.
fn free_ports() -> (u16, u16) {
    let a = std::net::TcpListener::bind("127.0.0.1:0").expect("a free port");
    let b = std::net::TcpListener::bind("127.0.0.1:0").expect("a free port");
    let ports = (
        a.local_addr().expect("address").port(),
        b.local_addr().expect("address").port(),
    );
    drop((a, b));
    ports
}

fn user_name() -> String {
    let output = Command::new("id").arg("-un").output().expect("id runs");
    assert!(output.status.success(), "id -un failed");
    String::from_utf8_lossy(&output.stdout).trim().to_string()
}

/// `slurmd -C`'s description of this machine (CPUs, sockets, cores, threads, memory), the node line
/// of the configuration, so that slurmd finds the hardware it is told about.
fn node_hardware(slurmd: &Path) -> String {
    let output = Command::new(slurmd)
        .arg("-C")
        .output()
        .expect("slurmd -C runs");
    let text = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(output.status.success(), "slurmd -C failed: {text}");
    let line = text
        .lines()
        .find(|l| l.starts_with("NodeName="))
        .unwrap_or_else(|| panic!("slurmd -C printed no NodeName line: {text}"));
    // Drop NodeName (the test names its node) and keep CPUs=, Boards=, ... RealMemory=.
    line.split_whitespace()
        .filter(|field| !field.starts_with("NodeName="))
        .collect::<Vec<_>>()
        .join(" ")
}

fn tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| format!("(unreadable: {e})"));
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(30)..].join("\n")
}

/// A daemon this test started, with the log to show if it fails.
struct Daemon {
    name: &'static str,
    child: Child,
    log: PathBuf,
}

/// The cluster: its folder and daemons. Dropping it cancels what is still queued and stops every
/// daemon by its pid (SIGTERM, then SIGKILL after 10 s), in reverse order of starting.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
    bin: PathBuf,
    daemons: Vec<Daemon>,
}

impl Cluster {
    /// Starts munged, slurmctld and slurmd, and waits until the node takes jobs.
    fn start() -> Cluster {
        let munged = tool("/usr/sbin/munged");
        let mungekey = tool("/usr/sbin/mungekey");
        let slurmctld = tool("/usr/sbin/slurmctld");
        let slurmd = tool("/usr/sbin/slurmd");
        let bin = tool("/usr/bin/sinfo")
            .parent()
            .expect("/usr/bin")
            .to_path_buf();
        for client in ["sbatch", "scancel", "squeue"] {
            tool(&format!("/usr/bin/{client}"));
        }

        let dir = tempfile::Builder::new()
            .prefix("illum-slurm-")
            .tempdir()
            .expect("temp dir");
        let root = dir.path().to_path_buf();
        // munged refuses a socket whose folders are not searchable by everyone, and a key that
        // anyone else can read.
        std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o755)).expect("chmod");
        let folder = |name: &str, mode: u32| {
            let path = root.join(name);
            std::fs::create_dir_all(&path).expect("mkdir");
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode)).expect("chmod");
            path
        };
        let key_dir = folder("munge-key", 0o700);
        let run = folder("run", 0o755);
        let logs = folder("log", 0o755);
        let state = folder("state", 0o755);
        let spool = folder("spool", 0o755);

        let key = key_dir.join("munge.key");
        let status = Command::new(&mungekey)
            .arg("--create")
            .arg(format!("--keyfile={}", key.display()))
            .status()
            .expect("mungekey runs");
        assert!(status.success(), "mungekey --create failed");
        let socket = run.join("munge.socket");

        let user = user_name();
        // slurmctld runs only on the host its configuration names.
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .expect("the host name")
            .trim()
            .split('.')
            .next()
            .unwrap_or_default()
            .to_string();
        let (ctld_port, slurmd_port) = free_ports();
        let node = "illum-node";
        let hardware = node_hardware(&slurmd);
        let conf = root.join("slurm.conf");
        let text = format!(
            "# A one-node cluster for tests/slurm.rs.\n\
             ClusterName=illumtest\n\
             SlurmctldHost={host}(127.0.0.1)\n\
             SlurmctldPort={ctld_port}\n\
             SlurmdPort={slurmd_port}\n\
             SlurmUser={user}\n\
             SlurmdUser={user}\n\
             AuthType=auth/munge\n\
             CredType=cred/munge\n\
             AuthInfo=socket={socket}\n\
             StateSaveLocation={state}\n\
             SlurmdSpoolDir={spool}\n\
             SlurmctldPidFile={run}/slurmctld.pid\n\
             SlurmdPidFile={run}/slurmd.pid\n\
             SlurmctldLogFile={logs}/slurmctld.log\n\
             SlurmdLogFile={logs}/slurmd.log\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\n\
             MpiDefault=none\n\
             MailProg=/bin/true\n\
             ReturnToService=2\n\
             SchedulerType=sched/builtin\n\
             # sbatch --wait polls every 2 s when MinJobAge / 2 <= 2 (else 8 s and more).\n\
             MinJobAge=5\n\
             NodeName={node} NodeHostname=localhost NodeAddr=127.0.0.1 {hardware} State=UNKNOWN\n\
             PartitionName=illum Nodes={node} Default=YES MaxTime=INFINITE State=UP\n",
            socket = socket.display(),
            state = state.display(),
            spool = spool.display(),
            run = run.display(),
            logs = logs.display(),
        );
        std::fs::write(&conf, text).expect("slurm.conf");

        let mut cluster = Cluster {
            dir,
            conf: conf.clone(),
            bin,
            daemons: Vec::new(),
        };
        cluster.spawn(
            "munged",
            Command::new(&munged)
                .arg("--foreground")
                .arg(format!("--socket={}", socket.display()))
                .arg(format!("--key-file={}", key.display()))
                .arg(format!("--pid-file={}", run.join("munged.pid").display()))
                .arg(format!(
                    "--seed-file={}",
                    key_dir.join("munged.seed").display()
                ))
                .arg(format!("--log-file={}", logs.join("munged.log").display())),
            &logs,
        );
        cluster.wait_for("munged's socket", |_| socket.exists());
        cluster.spawn(
            "slurmctld",
            Command::new(&slurmctld).arg("-D").arg("-f").arg(&conf),
            &logs,
        );
        cluster.spawn(
            "slurmd",
            Command::new(&slurmd)
                .arg("-D")
                .arg("-f")
                .arg(&conf)
                .arg("-N")
                .arg(node),
            &logs,
        );
        cluster.wait_for("the node to be idle", |cluster| {
            cluster
                .client("sinfo")
                .args(["--noheader", "--format=%T", "--nodes", node])
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
        });
        cluster
    }

    fn spawn(&mut self, name: &'static str, command: &mut Command, logs: &Path) {
        let log = logs.join(format!("{name}.out"));
        let file = std::fs::File::create(&log).expect("daemon log");
        let child = command
            .stdin(Stdio::null())
            .stdout(file.try_clone().expect("log handle"))
            .stderr(file)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        self.daemons.push(Daemon { name, child, log });
    }

    /// Polls `ready` until it holds; fails with every daemon's log if a daemon exits or time runs out.
    fn wait_for(&mut self, what: &str, mut ready: impl FnMut(&Cluster) -> bool) {
        let start = Instant::now();
        loop {
            if ready(self) {
                println!("slurm: {what} after {:.1} s", start.elapsed().as_secs_f64());
                return;
            }
            let exited: Vec<String> = self
                .daemons
                .iter_mut()
                .filter_map(|d| match d.child.try_wait() {
                    Ok(Some(status)) => Some(format!("{} exited: {status}", d.name)),
                    _ => None,
                })
                .collect();
            if !exited.is_empty() || start.elapsed() > START_TIMEOUT {
                panic!(
                    "Slurm did not start: waiting for {what}: {}\n{}",
                    if exited.is_empty() {
                        format!("timed out after {} s", START_TIMEOUT.as_secs())
                    } else {
                        exited.join("; ")
                    },
                    self.logs()
                );
            }
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    /// The last lines of every log, for a failure message.
    fn logs(&self) -> String {
        let mut text = String::new();
        let mut files: Vec<PathBuf> = self.daemons.iter().map(|d| d.log.clone()).collect();
        for name in ["munged.log", "slurmctld.log", "slurmd.log"] {
            files.push(self.dir.path().join("log").join(name));
        }
        for file in files.iter().filter(|f| f.exists()) {
            text += &format!("--- {}\n{}\n", file.display(), tail(file));
        }
        text
    }

    /// A Slurm client command talking to this cluster only.
    fn client(&self, name: &str) -> Command {
        let mut command = Command::new(self.bin.join(name));
        // Options a surrounding Slurm job or the user's shell might pass to the clients.
        for (key, _) in std::env::vars_os() {
            let key = key.to_string_lossy();
            if key.starts_with("SLURM_") || key.starts_with("SBATCH_") || key.starts_with("SQUEUE_")
            {
                command.env_remove(key.as_ref());
            }
        }
        command.env("SLURM_CONF", &self.conf);
        command
    }

    /// Submits `script` with `args` from `work` and waits for the whole array (`sbatch --wait`).
    fn submit_and_wait(&self, script: &Path, work: &Path, out: &Path, args: &[&Path]) -> Output {
        let mut child = self
            .client("sbatch")
            .arg("--wait")
            .arg("--cpus-per-task=1")
            .arg("--mem=1G")
            .arg(script)
            .args(args)
            .current_dir(work)
            .env("ILLUM", env!("CARGO_BIN_EXE_illum"))
            .env("ILLUM_OUT", out)
            // Every GPU run is validated: a validation message fails the task, and so the job.
            .env("ILLUM_VALIDATION", "1")
            .env_remove("ILLUM_DEVICE")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("sbatch runs");
        let start = Instant::now();
        while child.try_wait().expect("poll sbatch").is_none() {
            if start.elapsed() > JOB_TIMEOUT {
                let _ = child.kill();
                let _ = child.wait();
                panic!(
                    "sbatch --wait did not return in {} s\n{}",
                    JOB_TIMEOUT.as_secs(),
                    self.logs()
                );
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        let output = child.wait_with_output().expect("sbatch output");
        println!(
            "slurm: sbatch --wait returned {} after {:.1} s: {}",
            output.status,
            start.elapsed().as_secs_f64(),
            String::from_utf8_lossy(&output.stdout).trim()
        );
        output
    }

    /// Cancels whatever this cluster still runs and waits (up to 20 s) for its queue to empty, so
    /// that no job step outlives the daemons.
    fn cancel_everything(&self) {
        let user = user_name();
        let _ = self
            .client("scancel")
            .args(["--user", &user])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(20) {
            let queue = self
                .client("squeue")
                .args(["--noheader", "--format=%i"])
                .output();
            match queue {
                Ok(o) if o.status.success() && o.stdout.iter().all(u8::is_ascii_whitespace) => {
                    return
                }
                Ok(o) if o.status.success() => {}
                _ => return,
            }
            std::thread::sleep(Duration::from_millis(250));
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.daemons.iter().any(|d| d.name == "slurmctld") {
            self.cancel_everything();
        }
        while let Some(mut daemon) = self.daemons.pop() {
            if let Ok(Some(_)) = daemon.child.try_wait() {
                continue;
            }
            if let Ok(pid) = libc::pid_t::try_from(daemon.child.id()) {
                // SAFETY: kill(2) on the pid of a child this test spawned and has not yet reaped,
                // so the pid cannot have been reused by another process.
                unsafe { libc::kill(pid, libc::SIGTERM) };
            }
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(10) {
                if let Ok(Some(_)) = daemon.child.try_wait() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            if let Ok(None) = daemon.child.try_wait() {
                eprintln!("slurm: {} ignored SIGTERM; killing it", daemon.name);
                let _ = daemon.child.kill();
                let _ = daemon.child.wait();
            }
        }
    }
}

/// The sweep the array renders: `FRAMES` frames of a small scene orbiting a sphere.
fn write_inputs(work: &Path) -> PathBuf {
    std::fs::write(
        work.join("base.toml"),
        "[image]\nwidth = 32\nheight = 24\n[[objects]]\nmesh = \"sphere\"\n\
         [[lights]]\ntype = \"point\"\nposition = [2, 2, 2]\n",
    )
    .expect("base scene");
    let sweep = work.join("orbit.toml");
    std::fs::write(
        &sweep,
        format!(
            "[sweep]\nbase = \"base.toml\"\nframes = {FRAMES}\n[[sweep.vary]]\nkey = \"camera.eye\"\n\
             orbit = {{ center = [0, 0, 0], radius = 4, height = 1 }}\n"
        ),
    )
    .expect("sweep");
    sweep
}

/// Per task: (written outputs, skipped outputs), from `manifest-K.json`.
fn manifests(out: &Path) -> BTreeMap<usize, (Vec<String>, Vec<String>)> {
    (0..TASKS)
        .map(|task| {
            let path = out.join(format!("manifest-{task}.json"));
            let bytes = std::fs::read(&path)
                .unwrap_or_else(|e| panic!("array task {task} wrote no manifest: {e}"));
            let json: serde_json::Value =
                serde_json::from_slice(&bytes).expect("the manifest is JSON");
            let frames = json["frames"].as_array().expect("frames").clone();
            let with = |status: &str| -> Vec<String> {
                frames
                    .iter()
                    .filter(|f| f["status"] == status)
                    .map(|f| {
                        let output = f["output"].as_str().expect("output");
                        Path::new(output)
                            .file_name()
                            .expect("a file name")
                            .to_string_lossy()
                            .into_owned()
                    })
                    .collect()
            };
            let (written, skipped) = (with("written"), with("skipped"));
            assert_eq!(
                written.len() + skipped.len(),
                frames.len(),
                "task {task}: a frame neither written nor skipped: {json}"
            );
            assert_eq!(json["written"], written.len(), "task {task}: {json}");
            assert_eq!(json["skipped"], skipped.len(), "task {task}: {json}");
            (task, (written, skipped))
        })
        .collect()
}

/// Every frame's name, inode, size and modification time.
fn frame_files(out: &Path) -> BTreeMap<String, (u64, u64, i64, i64)> {
    std::fs::read_dir(out)
        .expect("output folder")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".png"))
        .map(|e| {
            let meta = e.metadata().expect("stat");
            (
                e.file_name().to_string_lossy().into_owned(),
                (meta.ino(), meta.size(), meta.mtime(), meta.mtime_nsec()),
            )
        })
        .collect()
}

#[test]
fn the_slurm_array_script_renders_every_frame_once_and_a_resubmission_writes_nothing() {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/batch/slurm-array.sh");
    assert!(script.exists(), "{} is missing", script.display());
    let cluster = Cluster::start();
    let work = cluster.dir.path().join("work");
    std::fs::create_dir_all(&work).expect("work folder");
    let sweep = write_inputs(&work);
    let out = work.join("renders");
    let expected: BTreeSet<String> = (0..FRAMES).map(|f| format!("orbit_{f:05}.png")).collect();

    // First submission: every frame written by exactly one task, the one whose shard holds it.
    let output = cluster.submit_and_wait(&script, &work, &out, &[&sweep]);
    assert!(
        output.status.success(),
        "the array failed: {}\n{}\n{}",
        String::from_utf8_lossy(&output.stderr),
        task_logs(&work),
        cluster.logs()
    );
    let first = manifests(&out);
    let mut written_by: BTreeMap<String, usize> = BTreeMap::new();
    for (task, (written, skipped)) in &first {
        assert!(
            skipped.is_empty(),
            "task {task} skipped {skipped:?} in a fresh folder"
        );
        for name in written {
            if let Some(other) = written_by.insert(name.clone(), *task) {
                panic!("{name} written by tasks {other} and {task}");
            }
            let frame: usize = name["orbit_".len()..name.len() - ".png".len()]
                .parse()
                .expect("a frame number");
            assert_eq!(frame % TASKS, *task, "{name} is not in shard {task}");
        }
    }
    let written: BTreeSet<String> = written_by.keys().cloned().collect();
    assert_eq!(written, expected, "the manifests' frames");
    let files = frame_files(&out);
    assert_eq!(
        files.keys().cloned().collect::<BTreeSet<_>>(),
        expected,
        "the frames on disk"
    );
    for name in &expected {
        let image = image::open(out.join(name)).expect("a complete PNG");
        assert_eq!((image.width(), image.height()), (32, 24), "{name}");
    }
    let logs = std::fs::read_dir(&work)
        .expect("work folder")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with("illum-batch-"))
        .count();
    assert_eq!(logs, TASKS, "one log per array task:\n{}", task_logs(&work));

    // Resubmission: every task finds its frames and skips them; no file is written again.
    let output = cluster.submit_and_wait(&script, &work, &out, &[&sweep]);
    assert!(
        output.status.success(),
        "the resubmitted array failed: {}\n{}\n{}",
        String::from_utf8_lossy(&output.stderr),
        task_logs(&work),
        cluster.logs()
    );
    let second = manifests(&out);
    for (task, (written, skipped)) in &second {
        assert!(written.is_empty(), "task {task} wrote {written:?} again");
        assert_eq!(
            skipped, &first[task].0,
            "task {task} skips exactly what it wrote"
        );
    }
    assert_eq!(
        frame_files(&out),
        files,
        "a frame's inode, size or modification time changed"
    );
}

/// Every array task's log (`illum-batch-<job>_<task>.out`), for a failure message.
fn task_logs(work: &Path) -> String {
    let mut logs: Vec<PathBuf> = std::fs::read_dir(work)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| {
                    p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("illum-batch-"))
                })
                .collect()
        })
        .unwrap_or_default();
    logs.sort();
    logs.iter()
        .map(|p| format!("--- {}\n{}", p.display(), tail(p)))
        .collect::<Vec<_>>()
        .join("\n")
}
