//! The `fretting` program on the block scene's quick variant: the files it promises,
//! and an interrupted run resumed from its checkpoint ending exactly where an
//! uninterrupted one does.
use std::path::{Path, PathBuf};
use std::process::Command;

fn fretting(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fretting")).args(args).output().unwrap()
}

/// The example scene `examples/scenes/NAME.toml`.
fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../examples/scenes/{name}.toml"))
}

fn scene() -> String {
    example("fig45_block").display().to_string()
}

/// `fretting run SCENE --out OUT --quick --quiet`, which must succeed.
fn run_quick(scene: &Path, out: &Path) {
    let o = fretting(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quick",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn fresh(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// history.csv without the wall-clock column.
fn history(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("history.csv"))
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect()
}

#[test]
fn run_writes_fields_series_and_plots_and_resumes_exactly() {
    let full = fresh("cli_full");
    let o = fretting(&["run", &scene(), "--out", full.to_str().unwrap(), "--quick"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = String::from_utf8_lossy(&o.stdout);
    assert!(summary.contains("Newton iterations") && summary.contains("worn volume"), "{summary}");
    for f in [
        "history.csv",
        "snapshots.csv",
        "surface.pvd",
        "surface_00000.csv",
        "surface_00000.vtu",
        "checkpoint.bin",
        "summary.txt",
        "pressure_profile.png",
        "wear_profile.png",
        "pressure_map.png",
        "wear_map.png",
        "max_pressure_evolution.png",
        "worn_volume_evolution.png",
    ] {
        let p = full.join(f);
        assert!(
            p.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{} missing or empty",
            p.display()
        );
    }
    let png = std::fs::read(full.join("pressure_map.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(history(&full).len(), 1 + 4 + 5 * 8);

    let part = fresh("cli_resumed");
    let o = fretting(&[
        "run",
        &scene(),
        "--out",
        part.to_str().unwrap(),
        "--quick",
        "--stop-after",
        "17",
        "--quiet",
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("stopped at increment 17"));
    let o = fretting(&[
        "run",
        &scene(),
        "--out",
        part.to_str().unwrap(),
        "--quick",
        "--resume",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(history(&full), history(&part), "resumed history differs");
    let last = |d: &Path| std::fs::read_to_string(d.join("surface_00006.csv")).unwrap();
    assert_eq!(last(&full), last(&part), "resumed fields differ");

    // A checkpoint of the quick program does not resume the full one.
    let o = fretting(&["run", &scene(), "--out", part.to_str().unwrap(), "--resume", "--quiet"]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("different scene"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `--resume` into a damaged folder (the issue's cases: history.csv missing, not text or
/// with rows deleted, snapshots.csv missing) is refused naming the file, and changes
/// nothing; before, it exited 0 with a short history or overwrote surface_00000.
#[test]
fn a_damaged_run_folder_is_not_resumed() {
    let base = fresh("cli_damaged");
    let stopped = |name: &str| {
        let dir = base.join(name);
        let out = dir.to_str().unwrap().to_string();
        let o =
            fretting(&["run", &scene(), "--out", &out, "--quick", "--stop-after", "30", "--quiet"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        dir
    };
    let history = |d: &Path| d.join("history.csv");
    type Damage<'a> = &'a dyn Fn(&Path);
    let cases: [(&str, Damage, &str); 4] = [
        ("missing", &|d| std::fs::remove_file(history(d)).unwrap(), "history.csv: missing"),
        ("binary", &|d| std::fs::write(history(d), [0xff, 0xfe, 0xfd]).unwrap(), "not text"),
        (
            "short",
            &|d| {
                let text = std::fs::read_to_string(history(d)).unwrap();
                let lines: Vec<&str> = text.lines().collect();
                let kept = [&lines[..5], &lines[9..]].concat().join("\n") + "\n";
                std::fs::write(history(d), kept).unwrap()
            },
            "history.csv: it holds",
        ),
        (
            "no-index",
            &|d| std::fs::remove_file(d.join("snapshots.csv")).unwrap(),
            "snapshots.csv: it lists 0",
        ),
    ];
    for (name, damage, expect) in cases {
        let dir = stopped(name);
        damage(&dir);
        let before = files(&dir);
        let o = fretting(&[
            "run",
            &scene(),
            "--out",
            dir.to_str().unwrap(),
            "--quick",
            "--resume",
            "--quiet",
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(expect) && e.contains("--force"), "{name}: {e}");
        assert_eq!(files(&dir), before, "{name}: the refused resume changed the folder");
    }
}

#[test]
fn bad_scene_and_arguments_fail_with_a_message() {
    let dir = fresh("cli_bad");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(scene()).unwrap().replace("\nmu = 0.4", "\nmu = 0.4\nmue = 0.1"),
    )
    .unwrap();
    let o = fretting(&["check", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("unknown field `mue`") && e.contains("line"), "{e}");
    // A scene refused when read leaves no output folder behind.
    let unsupported = dir.join("unsupported.toml");
    std::fs::write(
        &unsupported,
        std::fs::read_to_string(scene()).unwrap().replace(
            "{ face = \"xmin\", kind = \"symmetry\" }, { face = \"ymin\", kind = \"symmetry\" }",
            "",
        ),
    )
    .unwrap();
    let out = dir.join("never");
    let o = fretting(&["run", unsupported.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && e.contains("body.supports: the supports leave 6 rigid-body mode(s)")
            && !out.exists(),
        "{e}"
    );
    let o = fretting(&["run", "nowhere.toml", "--out", dir.to_str().unwrap()]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("nowhere.toml"));
    let o = fretting(&["frobnicate"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("usage"));
    // An empty --out would write into the current folder.
    let o = fretting(&["run", &scene(), "--out", ""]);
    assert!(
        !o.status.success()
            && String::from_utf8_lossy(&o.stderr).contains("--out: the directory name is empty"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn help_version_and_a_closed_pipe() {
    for (args, word) in [
        (&["run", "--help"][..], "--until-steady"),
        (&["help", "check"], "fretting check"),
        (&["plot", "-h"], "--ramp"),
        (&["--help"], "fretting help"),
    ] {
        let o = fretting(args);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(
            String::from_utf8_lossy(&o.stdout).contains(word),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
    let o = fretting(&["--version"]);
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        format!("fretting {}", env!("CARGO_PKG_VERSION"))
    );
    // stdout a pipe whose reader is gone: every write fails with EPIPE, which ends the
    // output instead of panicking.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o =
        Command::new(env!("CARGO_BIN_EXE_fretting")).arg("--help").stdout(writer).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && !stderr.contains("panicked"), "{:?}: {stderr}", o.status);
}

/// `--until-steady` stops a cyclic program at the first cycle that ends a window of
/// `STEADY_WINDOW` (10) cycles whose changes were all below the tolerance: with a
/// tolerance of 1, cycle 12 (the first change is cycle 2's, the first change of the
/// wear per cycle cycle 3's); with 1e-12 the quick program runs to its end.
#[test]
fn until_steady_stops_at_the_steady_cycle() {
    let dir = fresh("cli_steady");
    let o = fretting(&[
        "run",
        &scene(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
        "--until-steady",
        "1",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
    assert!(summary.contains("steady at cycle 12: over its last 10 cycles"), "{summary}");
    // The folder holds a run stopped before its end: replacing it takes --force.
    let o = fretting(&[
        "run",
        &scene(),
        "--out",
        dir.to_str().unwrap(),
        "--quick",
        "--quiet",
        "--until-steady",
        "1e-12",
        "--force",
    ]);
    assert!(
        o.status.success() && String::from_utf8_lossy(&o.stdout).contains("status: finished"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = fretting(&["run", &scene(), "--out", dir.to_str().unwrap(), "--until-steady", "-1"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("positive"));
}

/// A quarter half-space patch of 0.06 m under a 100 m sphere: 0.01 mm of indentation
/// gives a contact radius of 0.032 m (inside), 0.1 mm one of 0.1 m (beyond the patch).
const EDGE_SCENE: &str = r#"
title = "contact outgrowing its patch"
[body]
model = "half-space"
young = 210e9
poisson = 0.3
symmetry = ["xmin", "ymin"]
[contact]
region = [[0.0, 0.06], [0.0, 0.06]]
elements = [12, 12]
profile = { kind = "sphere", radius = 100.0 }
mu = 0.0
EDGE
[[program]]
kind = "ramp"
increments = 1
indentation = 1e-5
[[program]]
kind = "ramp"
increments = 1
indentation = 1e-4
"#;

#[test]
fn contact_at_the_patch_edge_is_told_or_refused() {
    let dir = fresh("cli_edge");
    std::fs::create_dir_all(&dir).unwrap();
    let warn = dir.join("warn.toml");
    std::fs::write(&warn, EDGE_SCENE.replace("EDGE", "")).unwrap();
    let out = dir.join("warn");
    let o = fretting(&["run", warn.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(stderr.contains("warning: at increment 2 the contact reaches"), "{stderr}");
    assert!(stdout.contains("warning: contact reached the edge of the contact patch in 1 increments (first at increment 2"), "{stdout}");
    // The summary says what the figures are of, and gives the full body's: 4 times the quarter's.
    let number_after = |text: &str, key: &str| -> f64 {
        text.split(key).nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap()
    };
    let quarter = number_after(&stdout, "at the end: normal force ");
    let full = number_after(&stdout, "The full body at the end: normal force ");
    assert!(
        stdout.contains("modelled part: a quarter of the body (symmetry planes x = 0, y = 0)")
            && (full - 4.0 * quarter).abs() <= 1e-6 * full,
        "{stdout}"
    );
    assert!(
        stdout.contains("largest over the run (the modelled part's): normal force")
            && stdout.contains("(increment 2)"),
        "{stdout}"
    );
    let rows: Vec<Vec<String>> = std::fs::read_to_string(out.join("history.csv"))
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let col = rows[0].iter().position(|c| c == "edge_contact_nodes").expect("edge column");
    assert_eq!(rows[1][col], "0", "the small indentation stays inside");
    // All 25 nodes of the sides x = 0.06 and y = 0.06 carry pressure (the contact radius is 0.1 m).
    assert_eq!(rows[2][col], "25");

    let strict = dir.join("error.toml");
    std::fs::write(&strict, EDGE_SCENE.replace("EDGE", "edge = \"error\"")).unwrap();
    let out = dir.join("error");
    let o = fretting(&["run", strict.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("increment 2 (cycle 0): the contact reaches the edge of the contact patch")
            && stderr.contains("enlarge the patch"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("history.csv")).unwrap().lines().count(),
        2,
        "only the first increment is recorded"
    );
}

/// Fig. 3 shortened to 5 cycles: at the paper's 20 increments per cycle 16 % of the wear
/// is worn in contact-entry increments and the summary says so; with 160 per cycle
/// (under 10 %) or `contact-entry = "interpolated"` it does not.
#[test]
fn wear_in_contact_entry_increments_is_told() {
    let dir = fresh("cli_entry");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(example("fig3_paper"))
        .unwrap()
        .replace("repeat = 500", "repeat = 5");
    let summary = |name: &str, text: String| {
        let (file, out) = (dir.join(format!("{name}.toml")), dir.join(name));
        std::fs::write(&file, text).unwrap();
        let o =
            fretting(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let paper = summary("paper", text.clone());
    assert!(
        paper.contains("warning: 16 % of the volume worn increment by increment (")
            && paper.contains("was worn by nodes in the increment they came into contact")
            && paper.contains("contact-entry = \"interpolated\""),
        "{paper}"
    );
    let fine = summary(
        "fine",
        text.replace("increments = 10, indentation", "increments = 80, indentation"),
    );
    assert!(!fine.contains("came into contact"), "{fine}");
    let interpolated = summary(
        "interpolated",
        text.replace("contact-entry = \"increment\"", "contact-entry = \"interpolated\""),
    );
    assert!(!interpolated.contains("came into contact"), "{interpolated}");
}

/// The first loading of Fig. 3's punch on the paper's 10 x 10 half-space grid in 40
/// fixed increments: the paper's wear rule wears 9 % more than the trapezoidal rule
/// would at the same solutions, and the summary says so; under the trapezoidal rule it
/// does not, nor under adaptive steps (the default), whose sub-steps the estimate judges
/// one by one (measured: 828 steps for the 40 increments, no warning).
#[test]
fn the_paper_wear_rules_time_error_is_told() {
    let dir = fresh("cli_rule");
    std::fs::create_dir_all(&dir).unwrap();
    let summary = |rule: &str, stepping: &str| {
        let text = format!(
            "title = \"first loading\"\n[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\nsymmetry = [\"xmin\", \"ymin\"]\n\
             [solver]\ntolerance = {{ relative = 1e-10 }}\ncontact-entry = \"increment\"\nwear-rule = \"{rule}\"\nstepping = \"{stepping}\"\n\
             [contact]\nregion = [[0.0, 0.1], [0.0, 0.1]]\nelements = [10, 10]\nprofile = {{ kind = \"square-quartic\", c = 0.75 }}\nmu = 0.3\nwear = 1e-8\n\
             [[program]]\nkind = \"ramp\"\nincrements = 40\nindentation = 7e-5\n"
        );
        let name = format!("{rule}_{stepping}");
        let (file, out) = (dir.join(format!("{name}.toml")), dir.join(&name));
        std::fs::write(&file, text).unwrap();
        let o =
            fretting(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let paper = summary("implicit", "fixed");
    assert!(
        paper.contains("at the same solutions wears 9 % less")
            && paper.contains("wear-rule = \"trapezoidal\""),
        "{paper}"
    );
    let trapezoidal = summary("trapezoidal", "fixed");
    assert!(!trapezoidal.contains("paper's wear rule"), "{trapezoidal}");
    let adaptive = summary("implicit", "adaptive");
    assert!(!adaptive.contains("paper's wear rule"), "{adaptive}");
}

/// `check` states the memory a scene needs; a 100 x 100 x 100 mesh (3 M DOFs, a factor
/// of about 8e9 non-zeros in the two blocks of its x-y mirror, 78 GB estimated without
/// full fields) is refused before
/// anything is assembled.
#[test]
fn check_states_memory_and_refuses_what_cannot_fit() {
    let o = fretting(&["check", &scene()]);
    assert!(
        o.status.success() && String::from_utf8_lossy(&o.stdout).contains("memory: about"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let dir = fresh("cli_memory");
    std::fs::create_dir_all(&dir).unwrap();
    let punch = example("fig2_punch1");
    let text = std::fs::read_to_string(punch)
        .unwrap()
        .replace(
            "elements = 10 }, { to = 1.0, elements = 10, first = 0.01 }",
            "elements = 50 }, { to = 1.0, elements = 50, first = 0.01 }",
        )
        .replace("elements = 20, last", "elements = 100, last");
    let big = dir.join("big.toml");
    std::fs::write(&big, text).unwrap();
    let o = fretting(&["check", big.to_str().unwrap()]);
    if fretting::sizes::available_memory() < 80_000_000_000 {
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success()
                && e.contains("the condensed model (K, its factor and W, estimated) would take"),
            "{e}"
        );
    }
}

/// A run without wear (mu = 0.3, k = 0) draws no wear plots, which would be empty.
#[test]
fn a_run_without_wear_draws_no_wear_plots() {
    let dir = fresh("cli_no_wear");
    run_quick(&example("fretting_sphere_half"), &dir);
    assert!(dir.join("pressure_map.png").exists() && dir.join("fretting_loop.png").exists());
    for f in ["wear_map.png", "wear_profile.png", "worn_volume_evolution.png"] {
        assert!(!dir.join(f).exists(), "{f}");
    }
}

/// Under an address-space limit (`ulimit -v 2000000`, 2 GB: a batch job's), a scene
/// whose contact patch needs more (2001 x 2001 nodes, about 4 GB) is refused against
/// the limit, not the machine's memory, instead of aborting in an allocation.
#[test]
fn the_memory_check_respects_the_process_limit() {
    let dir = fresh("cli_ulimit");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(example("halfspace_fretting_wear"))
        .unwrap()
        .replace("elements = [24, 12]", "elements = [2000, 2000]");
    let scene = dir.join("big.toml");
    std::fs::write(&scene, text).unwrap();
    let bin = env!("CARGO_BIN_EXE_fretting");
    let o = std::process::Command::new("bash")
        .args(["-c", &format!("ulimit -v 2000000; exec {bin} check {}", scene.display())])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("a contact patch of 2001 x 2001 nodes would take"), "{e}");
}

/// The README's own scene (its TOML block) is one the program accepts and runs.
#[test]
fn the_readme_scene_runs() {
    let readme = include_str!("../../README.md");
    let block = readme.split("```toml\n").nth(1).and_then(|b| b.split("```").next());
    let dir = fresh("cli_readme_scene");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("my.toml");
    std::fs::write(&file, block.expect("README has a TOML block")).unwrap();
    run_quick(&file, &dir.join("out"));
    let summary = std::fs::read_to_string(dir.join("out/summary.txt")).unwrap();
    assert!(summary.contains("fretting regime: gross slip"), "{summary}");
}

/// `check`'s run-time estimate: every cycle, and for a scene with cycle jumps the least
/// the jumps need (the main job: 500 cycles with outputs every 50th, 50 increments
/// each; `jump::fewest_cycles` computes 31 of them, 1550 increments).
#[test]
fn check_estimates_the_run_time_with_and_without_jumps() {
    let o = fretting(&["check", example("fig3_wear_cycles").to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && out.contains("run time: about"), "{out}");
    assert!(out.contains("with the scene's cycle jumps (jump = 2e-2): at least"), "{out}");
    assert!(out.contains("for the 1550 increments of the fewest cycles"), "{out}");
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A folder that holds anything, a finished run of the same scene included, is refused
/// (untouched) unless --force, which removes exactly the older run's files.
#[test]
fn output_folders_never_mix_two_runs() {
    let dir = fresh("cli_reuse");
    let d = dir.to_str().unwrap();
    let ok = |o: std::process::Output| {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr))
    };
    let refused = |o: std::process::Output, word: &str| {
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(word), "{e}");
    };
    ok(fretting(&["run", &scene(), "--out", d, "--quick", "--quiet"]));
    let block = files(&dir);
    let summary = std::fs::read(dir.join("summary.txt")).unwrap();
    refused(
        fretting(&["run", &scene(), "--out", d, "--quick", "--quiet"]),
        "the finished run of this scene (a rerun would replace its results); continue a run with --resume, replace it with --force",
    );
    assert_eq!(std::fs::read(dir.join("summary.txt")).unwrap(), summary, "a finished run is kept");
    ok(fretting(&["run", &scene(), "--out", d, "--quick", "--quiet", "--force"]));
    assert_eq!(files(&dir), block, "a finished run of the same scene is replaced with --force");

    let other = dir.with_file_name("cli_reuse_edge.toml");
    std::fs::write(&other, EDGE_SCENE.replace("EDGE", "")).unwrap();
    refused(
        fretting(&["run", other.to_str().unwrap(), "--out", d, "--quiet"]),
        "the results of another scene",
    );
    assert_eq!(files(&dir), block, "a refused run leaves the folder as it was");
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    ok(fretting(&["run", other.to_str().unwrap(), "--out", d, "--quiet", "--force"]));
    let now = files(&dir);
    assert!(
        now.contains(&"notes.txt".to_string()) && now.contains(&"surface_00001.csv".to_string()),
        "{now:?}"
    );
    assert!(
        !now.contains(&"surface_00006.csv".to_string()),
        "a file of the older run is left: {now:?}"
    );
    refused(
        fretting(&["run", other.to_str().unwrap(), "--out", d, "--quiet"]),
        "files that no run wrote (notes.txt)",
    );

    let part = fresh("cli_reuse_part");
    let p = part.to_str().unwrap();
    ok(fretting(&["run", &scene(), "--out", p, "--quick", "--quiet", "--stop-after", "3"]));
    refused(
        fretting(&["run", &scene(), "--out", p, "--quick", "--quiet"]),
        "an unfinished run of this scene (at increment 3 of 44)",
    );
    refused(fretting(&["run", &scene(), "--out", p, "--quick", "--resume", "--force"]), "give one");
}

/// SIGINT and SIGTERM at a random moment of the Fig. 3 run (10,000 increments, 1.3 to
/// 2.5 s after its setup with chord steps) stop it after the current increment with a checkpoint and a
/// non-zero exit (128 + signal); resumed, it ends exactly where an uninterrupted run
/// does. The moments come from a seed, printed on failure (FRETTING_SIGNAL_SEED=N
/// repeats one).
#[test]
fn signals_checkpoint_and_resume_exactly() {
    use std::io::BufRead;
    let fig3 = example("fig3_paper").display().to_string();
    let whole = fresh("cli_signal_whole");
    let o = fretting(&["run", &fig3, "--out", whole.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resumes_equal = |dir: &Path, case: &str| {
        let o = fretting(&["run", &fig3, "--out", dir.to_str().unwrap(), "--resume", "--quiet"]);
        assert!(o.status.success(), "{case}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(history(&whole) == history(dir), "{case}: resumed history differs");
        let last = |d: &Path| std::fs::read_to_string(d.join("surface_00021.csv")).unwrap();
        assert!(last(&whole) == last(dir), "{case}: resumed fields differ");
    };
    // After increment 2491 a node pulls by 40 mN, within the paper-theta residual
    // (60 mN) the state was accepted at: its checkpoint resumes (it was refused once).
    let pulled = fresh("cli_signal_pulled");
    let at = ["run", &fig3, "--out", pulled.to_str().unwrap(), "--stop-after", "2491", "--quiet"];
    assert!(fretting(&at).status.success());
    resumes_equal(&pulled, "stopped after increment 2491");
    let seed: u64 = std::env::var("FRETTING_SIGNAL_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .subsec_nanos() as u64
        });
    for (k, (signal, name)) in
        [(libc::SIGINT, "SIGINT"), (libc::SIGTERM, "SIGTERM")].into_iter().enumerate()
    {
        let delay = std::time::Duration::from_millis(((seed >> (8 * k)) % 1200) as u64);
        let dir = fresh(&format!("cli_signal_{name}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_fretting"))
            .args(["run", &fig3, "--out", dir.to_str().unwrap()])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // The first progress line comes once the handlers are in place.
        let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
        let mut line = String::new();
        err.read_line(&mut line).unwrap();
        std::thread::sleep(delay);
        unsafe { libc::kill(child.id() as i32, signal) };
        let mut rest = String::new();
        std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
        let status = child.wait().unwrap();
        let case = format!("seed {seed}, {name} after {delay:?}");
        if status.success() {
            // The run ended before the signal came (or after its last increment): nothing to resume.
            assert!(
                rest.contains("100.0% cycle 500/500"),
                "{case}: finished although signalled: {rest}"
            );
            continue;
        }
        assert_eq!(status.code(), Some(128 + signal), "{case}: {rest}");
        assert!(
            rest.contains(&format!("interrupted by {name} after increment"))
                && rest.contains("--resume"),
            "{case}: {rest}"
        );
        resumes_equal(&dir, &case);
    }
}

/// `fretting compare` of the block's quick program at 8, 16 and 32 increments per
/// cycle: one row per cycle with every run's values as their history.csv has them at
/// the end of ramp 2 (Q2 = -100 MPa), the Richardson columns consistent with those
/// values, both charts; and its refusals.
#[test]
fn compare_puts_refined_runs_side_by_side() {
    let base = std::fs::read_to_string(scene()).unwrap();
    let dirs: Vec<PathBuf> = [1, 2, 4]
        .iter()
        .map(|m| {
            let text = base
                .replace(
                    "{ increments = 2, loads = { Q2 = 1e8 } }",
                    &format!("{{ increments = {}, loads = {{ Q2 = 1e8 }} }}", 2 * m),
                )
                .replace(
                    "{ increments = 4, loads = { Q2 = -1e8 } }",
                    &format!("{{ increments = {}, loads = {{ Q2 = -1e8 }} }}", 4 * m),
                )
                .replace(
                    "{ increments = 2, loads = { Q2 = 0.0 } }",
                    &format!("{{ increments = {}, loads = {{ Q2 = 0.0 }} }}", 2 * m),
                );
            let d = fresh(&format!("cli_compare_n{}", 8 * m));
            std::fs::create_dir_all(&d).unwrap();
            let s = d.join("scene.toml");
            std::fs::write(&s, text).unwrap();
            let out = d.join("run");
            run_quick(&s, &out);
            out
        })
        .collect();
    let out = fresh("cli_compare");
    let args = |extra: &[&str]| -> Vec<String> {
        ["compare"]
            .iter()
            .map(|s| s.to_string())
            .chain(dirs.iter().map(|d| d.display().to_string()))
            .chain(extra.iter().map(|s| s.to_string()))
            .collect()
    };
    let run = |a: &[String]| fretting(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let o = run(&args(&["--out", out.to_str().unwrap(), "--ramp", "2", "--refinement", "2"]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    assert_eq!(rows.iter().map(|r| r[0] as usize).collect::<Vec<_>>(), [1, 2, 3, 4, 5], "{csv}");
    // The three directories are all named "run": labelled run1, run2, run3.
    assert!(csv.starts_with("cycle,run1_worn_volume_m3,run1_max_pressure_Pa,run1_normal_force_N,run1_stick_area_m2,run2_worn_volume_m3"), "{csv}");
    assert!(csv.lines().next().unwrap().ends_with("run3_stick_area_m2,order_worn_volume,limit_worn_volume_m3,order_max_pressure,limit_max_pressure_Pa"), "{csv}");
    // The worn volume at Q2 = -100 MPa of each cycle, from each run's own history.
    for (k, d) in dirs.iter().enumerate() {
        let history = std::fs::read_to_string(d.join("history.csv")).unwrap();
        let names: Vec<&str> = history.lines().next().unwrap().split(',').collect();
        let col = |n: &str| names.iter().position(|x| *x == n).unwrap();
        let (cycle, ramp, worn) = (col("cycle"), col("ramp"), col("worn_volume_m3"));
        for row in &rows {
            let last = history
                .lines()
                .skip(1)
                .map(|l| l.split(',').collect::<Vec<_>>())
                .filter(|f| f[cycle] == (row[0] as usize).to_string() && f[ramp] == "1")
                .last()
                .unwrap();
            assert_eq!(
                row[1 + 4 * k],
                last[worn].parse::<f64>().unwrap(),
                "run {k}, cycle {}",
                row[0]
            );
        }
    }
    // Richardson's columns from the three runs' values, where they converge monotonically.
    let mut extrapolated = 0;
    for row in &rows {
        let r = [row[1], row[5], row[9]];
        let (d1, d2) = (r[1] - r[0], r[2] - r[1]);
        if d1.signum() == d2.signum() && d2.abs() < d1.abs() {
            let p = (d1 / d2).ln() / 2f64.ln();
            assert!(
                (row[13] - p).abs() < 1e-9 * p.abs()
                    && (row[14] - (r[2] + d2 / (2f64.powf(p) - 1.0))).abs() < 1e-12 * r[2].abs(),
                "{row:?}"
            );
            extrapolated += 1;
        } else {
            assert!(row[13].is_nan() && row[14].is_nan(), "{row:?}");
        }
    }
    eprintln!("{}\n{extrapolated} of 5 cycles extrapolated", String::from_utf8_lossy(&o.stdout));
    for f in
        ["compare_worn_volume.png", "compare_worn_volume_error.png", "compare_max_pressure.png"]
    {
        assert_eq!(&std::fs::read(out.join(f)).unwrap()[..8], b"\x89PNG\r\n\x1a\n", "{f}");
    }
    // Refusals, each naming its problem.
    let refused = |a: Vec<String>, what: &str| {
        let o = run(&a);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(what), "{a:?}: {e}");
    };
    refused(args(&[]), "compare needs --out DIR");
    refused(
        args(&["--out", out.to_str().unwrap(), "--ramp", "0"]),
        "--ramp 0: a ramp of the cycle, from 1",
    );
    refused(args(&["--out", out.to_str().unwrap(), "--ramp", "4"]), "no cycle with a ramp 4");
    refused(args(&["--out", out.to_str().unwrap(), "--refinement", "1"]), "must be above 1");
    refused(
        vec![
            "compare".into(),
            dirs[0].display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ],
        "two run directories or more",
    );
    refused(
        vec![
            "compare".into(),
            dirs[0].display().to_string(),
            dirs[1].display().to_string(),
            "--out".into(),
            out.display().to_string(),
            "--refinement".into(),
            "2".into(),
        ],
        "three runs or more",
    );
    refused(
        vec![
            "compare".into(),
            dirs[0].display().to_string(),
            "nowhere".into(),
            "--out".into(),
            out.display().to_string(),
        ],
        "nowhere",
    );
}

/// Runs `scene` with `extra` appended and without it, in a fresh folder `name`, each of
/// which must succeed: the two run folders (with, without).
fn with_and_without(name: &str, scene: &str, extra: &str) -> (PathBuf, PathBuf) {
    let dir = fresh(name);
    std::fs::create_dir_all(&dir).unwrap();
    let (with, without) = (dir.join("with.toml"), dir.join("without.toml"));
    std::fs::write(&with, format!("{scene}\n{extra}")).unwrap();
    std::fs::write(&without, scene).unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    for (scene, out) in [(&with, &a), (&without, &b)] {
        let o =
            fretting(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    (a, b)
}

/// A scene that asks for the body (`[output] body = true`) keeps the factorisation of K
/// and writes the displacement field with each output; the same scene without it
/// condenses onto the surface alone (`Model::keeps_factor`), writes no body and gives
/// the same surface history.
#[test]
fn a_scene_that_asks_for_the_body_gets_its_displacement_field() {
    let punch = example("fig2_punch1");
    let coarse = std::fs::read_to_string(punch)
        .unwrap()
        .replace(
            "elements = 10 }, { to = 1.0, elements = 10, first = 0.01 }",
            "elements = 4 }, { to = 1.0, elements = 3, first = 0.025 }",
        )
        .replace("elements = 20, last = 0.01", "elements = 6, last = 0.025")
        .replace("increments = 40", "increments = 4");
    let (a, b) = with_and_without("cli_body", &coarse, "[output]\nbody = true\n");
    let vtu =
        std::fs::read_to_string(a.join("body_00000.vtu")).expect("the body's field is written");
    assert!(vtu.contains("displacement") && a.join("body.pvd").exists(), "{vtu:.300}");
    assert!(!b.join("body_00000.vtu").exists() && !b.join("body.pvd").exists());
    assert_eq!(history(&a), history(&b), "the surface does not depend on keeping the factor");
}

/// A half-space scene that asks for the stresses below the surface writes them with
/// each snapshot (the whole unfolded contact, every layer), as ParaView reads them, and
/// the same surface history as without; their largest shear after the indentation is
/// Hertz's 0.31 p0 (the scene's summary gives p0) within 0.03 p0: the grid has 8 nodes
/// per contact radius and the layers are 0.12 a apart.
#[test]
fn a_scene_that_asks_for_stresses_gets_them_below_the_surface() {
    let base = std::fs::read_to_string(example("halfspace_hertz"))
        .unwrap()
        .replace("increments = 40", "increments = 4");
    let (a, b) =
        with_and_without("cli_stresses", &base, "[output.stresses]\ndepth = 0.08\nlayers = 9\n");
    let vtu =
        std::fs::read_to_string(a.join("stresses_00000.vtu")).expect("the stresses are written");
    assert!(a.join("stresses.pvd").exists() && !b.join("stresses.pvd").exists());
    // 21 x 21 unfolded node lines (the quarter's 11 mirrored twice) at 9 layers.
    assert!(vtu.contains("NumberOfPoints=\"3969\" NumberOfCells=\"3200\""), "{vtu:.300}");
    let tau = vtu_values(&vtu, "max_shear_Pa").into_iter().fold(0.0, f64::max);
    let summary = std::fs::read_to_string(a.join("summary.txt")).unwrap();
    // R, E*, P, a, p0: Hertz's p0 of the scene's load.
    let p0 = numbers_after(&summary, "Hertz")[4];
    eprintln!("largest shear {:.4} p0", tau / p0);
    assert!((tau / p0 - 0.31).abs() < 0.03, "largest shear {tau} Pa against p0 = {p0} Pa");
    assert_eq!(history(&a), history(&b), "asking for stresses changes no result");
}

/// The values of the VTU point-data array `name`.
fn vtu_values(vtu: &str, name: &str) -> Vec<f64> {
    let start = vtu.find(&format!("Name=\"{name}\"")).unwrap();
    let body = &vtu[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()];
    body.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

/// An FE body's stresses below the contact (`fe::Body::nodal_stresses`, the contact's
/// traction on its face): a sphere (R = 100 m) pressed 0.07 mm into a steel block of
/// 1.2 x 1.2 x 0.6 m (a quarter, 0.01 m elements under the contact: 8.7 per radius),
/// frictionless. On the axis, against Hertz's stresses (Johnson eq. 3.45) of the
/// computed load: σz within 2 % of p0 and σr within 3 % from 0.01 to 0.2 m deep
/// (measured 2026-12-25: 1.3 % and 1.9 %, the elements' first-order corner values and
/// the finite block), σz = -p0 on the surface within 0.5 % (the nodal pressure).
/// `[output] body = true` writes the stresses on the whole mesh too.
#[test]
fn an_fe_body_gets_its_stresses_below_the_contact() {
    let scene = "title = \"FE Hertz stresses\"\n[body]\nyoung = 210e9\npoisson = 0.3\n\
        mesh.x = { from = 0.0, segments = [{ to = 0.12, elements = 12 }, { to = 0.6, elements = 8, first = 0.01 }] }\n\
        mesh.y = { from = 0.0, segments = [{ to = 0.12, elements = 12 }, { to = 0.6, elements = 8, first = 0.01 }] }\n\
        mesh.z = { from = -0.6, segments = [{ to = -0.2, elements = 6, last = 0.01 }, { to = 0.0, elements = 20 }] }\n\
        supports = [{ face = \"zmin\", kind = \"fixed\" }, { face = \"xmin\", kind = \"symmetry\" }, { face = \"ymin\", kind = \"symmetry\" }]\n\
        [solver]\nstepping = \"fixed\"\n\
        [contact]\nregion = [[0.0, 0.12], [0.0, 0.12]]\nprofile = { kind = \"sphere\", radius = 100.0 }\nmu = 0.0\nwear = 0.0\n\
        [[program]]\nkind = \"ramp\"\nincrements = 2\nindentation = 7e-5\n";
    let extra =
        "[output]\nbody = true\n[output.stresses]\ndepth = 0.2\nx = [0.0, 0.0]\ny = [0.0, 0.0]\n";
    let (a, b) = with_and_without("cli_fe_stresses", scene, extra);
    assert_eq!(history(&a), history(&b), "asking for stresses changes no result");
    let summary = std::fs::read_to_string(a.join("summary.txt")).unwrap();
    let h = numbers_after(&summary, "Hertz");
    let (radius, p0, nu) = (h[3], h[4], 0.3);
    let vtu = std::fs::read_to_string(a.join("stresses_00000.vtu")).unwrap();
    let (stress, points) = (vtu_values(&vtu, "stress_Pa"), vtu_values(&vtu, "coordinates_m"));
    assert_eq!(points.len(), 3 * 21, "the axis node at the surface and its 20 layers");
    let (mut worst_z, mut worst_r): (f64, f64) = (0.0, 0.0);
    for (k, s) in stress.chunks(6).enumerate() {
        let z = -points[3 * k + 2] / radius;
        if z == 0.0 {
            assert!((s[2] / p0 + 1.0).abs() < 5e-3, "σz on the surface {} p0", s[2] / p0);
            continue;
        }
        let sz = -1.0 / (1.0 + z * z);
        let sr = -((1.0 + nu) * (1.0 - z * (1.0 / z).atan()) - 0.5 / (1.0 + z * z));
        worst_z = worst_z.max((s[2] / p0 - sz).abs());
        worst_r = worst_r.max((s[0] / p0 - sr).abs());
    }
    eprintln!("FE stresses on the axis against Hertz: σz within {worst_z:.4} p0, σr within {worst_r:.4} p0");
    assert!(worst_z < 0.02 && worst_r < 0.03, "{worst_z} {worst_r}");
    let body = std::fs::read_to_string(a.join("body_00000.vtu")).unwrap();
    assert!(body.contains("Name=\"stress_Pa\"") && body.contains("Name=\"von_mises_Pa\""));
}

/// The crack-initiation criteria on an FE body (`fretting_sphere_half`, partial slip,
/// 3 cycles): the largest Smith–Watson–Topper parameter is on the surface at the first
/// node outside the contact's edge (x = 0.1 m, a = 0.0837 m, 0.02 m elements), as on
/// the half-space.
#[test]
fn an_fe_body_gets_crack_initiation_criteria() {
    let base = std::fs::read_to_string(example("fretting_sphere_half")).unwrap();
    let extra =
        "[output.stresses]\ndepth = 0.06\ny = [0.0, 0.0]\n\n[output.fatigue]\nplane-step = 10\n";
    let (a, b) = with_and_without("cli_fe_fatigue", &base, extra);
    assert_eq!(history(&a), history(&b), "asking for the criteria changes no result");
    let rows =
        csv_columns(&a.join("fatigue.csv"), &["cycle", "max_swt_Pa", "swt_x_m", "swt_depth_m"]);
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert!(r[1] > 0.0 && r[3] == 0.0 && (r[2].abs() - 0.1).abs() < 1e-9, "{r:?}");
    }
}

/// A partial-slip fretting-wear scene (`halfspace_fretting_wear`, 4 cycles) that asks
/// for the crack-initiation criteria over its cycles writes a row of fatigue.csv per
/// cycle and summary lines on them, with the same surface history as without. In the
/// first cycle the largest Smith–Watson–Topper parameter is on the surface at the
/// contact's edge, as the literature finds it for partial slip (`tests/halfspace.rs`
/// checks the same with the library: 1.076 a, the first node outside the contact,
/// a = 0.0837 m; here within one node spacing of a). Stopped inside cycle 3 and
/// resumed, the run writes the same rows but cycle 3's, whose stress history the stop
/// cut (documented in docs/outputs.md).
#[test]
fn a_scene_that_asks_for_fatigue_criteria_gets_them_per_cycle() {
    let base = std::fs::read_to_string(example("halfspace_fretting_wear"))
        .unwrap()
        .replace("repeat = 200", "repeat = 4");
    let extra =
        "[output.stresses]\ndepth = 0.042\nlayers = 6\nx = [-0.12, 0.12]\ny = [0.0, 0.0]\n\n\
                 [output.fatigue]\nplane-step = 10\nfatemi-socie = { k = 0.5, yield = 350e6 }\n";
    let (a, b) = with_and_without("cli_fatigue", &base, extra);
    assert_eq!(history(&a), history(&b), "asking for the criteria changes no result");
    assert!(!b.join("fatigue.csv").exists());
    assert!(a.join("crack_initiation.png").exists() && !b.join("crack_initiation.png").exists());
    let columns = ["cycle", "max_swt_Pa", "swt_x_m", "swt_depth_m", "max_fatemi_socie"];
    let rows = csv_columns(&a.join("fatigue.csv"), &columns);
    assert_eq!(rows.iter().map(|r| r[0]).collect::<Vec<_>>(), [1.0, 2.0, 3.0, 4.0]);
    let (radius, spacing) = (0.0837, 0.01);
    let first = &rows[0];
    eprintln!(
        "cycle 1: largest SWT {:.4e} Pa at x = {:.4} a, depth {}",
        first[1],
        first[2] / radius,
        first[3]
    );
    assert!(first[1] > 0.0 && first[4] > 0.0, "{first:?}");
    assert!(first[3] == 0.0 && (first[2].abs() - radius).abs() < spacing, "{first:?}");
    // Ruiz's parameter needs slip and traction: largest on the surface inside the
    // contact, in its slip annulus (the stick zone has none).
    let ruiz =
        csv_columns(&a.join("fatigue.csv"), &["max_ruiz_fdp_Pa2m", "ruiz_x_m", "ruiz_depth_m"]);
    eprintln!(
        "cycle 1: largest Ruiz FDP {:.4e} Pa2 m at x = {:.4} a",
        ruiz[0][0],
        ruiz[0][1] / radius
    );
    assert!(ruiz.iter().all(|r| r[0] > 0.0 && r[2] == 0.0), "{ruiz:?}");
    assert!((0.5 * radius..radius).contains(&ruiz[0][1].abs()), "{ruiz:?}");
    let summary = std::fs::read_to_string(a.join("summary.txt")).unwrap();
    assert!(summary.contains("crack initiation (fatigue.csv, 4 cycles evaluated)"), "{summary}");
    assert!(summary.contains("the largest Ruiz fretting damage parameter in cycle 1"), "{summary}");

    // 10 indentation increments, 20 per cycle: increment 55 is inside cycle 3.
    let with = a.parent().unwrap().join("with.toml");
    let part = a.parent().unwrap().join("part");
    let run = |extra: &[&str]| {
        let args =
            [&["run", with.to_str().unwrap(), "--out", part.to_str().unwrap(), "--quiet"], extra]
                .concat();
        let o = fretting(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&["--stop-after", "55"]);
    run(&["--resume"]);
    let resumed = csv_columns(&part.join("fatigue.csv"), &columns);
    let expected: Vec<_> = rows.iter().filter(|r| r[0] != 3.0).cloned().collect();
    assert_eq!(resumed, expected, "a resumed run's rows");
}

/// history.csv's resultant in global coordinates (force_x/y/z_N) is the nodes' frame
/// components turned and summed: on the half-space's flat face (frames n = +z, t = +x,
/// o = +y) the frame sums themselves, to round-off, through a fretting cycle.
#[test]
fn the_history_gives_the_resultant_in_global_coordinates() {
    let out = fresh("cli_global_force");
    run_quick(&example("halfspace_fretting"), &out);
    let names = ["normal_force_N", "tangential_force_t_N", "tangential_force_o_N"];
    let frame = csv_columns(&out.join("history.csv"), &names);
    let global = csv_columns(&out.join("history.csv"), &["force_z_N", "force_x_N", "force_y_N"]);
    let scale = frame.iter().map(|r| r[0].abs()).fold(0.0, f64::max);
    assert!(scale > 0.0 && frame.iter().any(|r| r[1].abs() > 1e-3 * scale), "{frame:?}");
    for (f, g) in frame.iter().zip(&global) {
        for k in 0..3 {
            assert!((f[k] - g[k]).abs() <= 1e-12 * scale, "{f:?} {g:?}");
        }
    }
}

/// The columns `names` of a CSV file, row by row.
fn csv_columns(path: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at: Vec<usize> =
        names.iter().map(|n| header.iter().position(|h| h == n).expect(n)).collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            at.iter().map(|&k| f[k].parse().unwrap()).collect()
        })
        .collect()
}

/// The numbers of the summary line that starts with `start`, in order.
fn numbers_after(summary: &str, start: &str) -> Vec<f64> {
    let line = summary
        .lines()
        .find(|l| l.starts_with(start))
        .unwrap_or_else(|| panic!("no line {start}:\n{summary}"));
    line[start.len()..]
        .split(|c: char| c.is_whitespace() || c == ',' || c == '(' || c == ')' || c == ';')
        .filter_map(|w| w.parse::<f64>().ok())
        .collect()
}

/// The ball-on-flat scene's fretting block (5 cycles, `--quick`): the regime, Q*, the
/// energy per cycle and the scar agree with what history.csv and the last surface CSV
/// give when computed here from their columns (Q* the largest |Q| of a cycle, the
/// energy its friction work, both doubled for the half model; gross slip where a row
/// has no stick area at |Q| = mu P; the scar the nodes above 1 % of the deepest wear,
/// mirrored about y = 0), to the summary's 5 printed digits.
#[test]
fn the_fretting_block_agrees_with_the_run_files() {
    let dir = fresh("cli_fretting_block");
    run_quick(&example("ball_on_flat"), &dir);
    let summary = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
    let rows = csv_columns(
        &dir.join("history.csv"),
        &[
            "cycle",
            "normal_force_N",
            "tangential_force_t_N",
            "tangential_force_o_N",
            "contact_area_m2",
            "stick_area_m2",
            "dissipation_increment_J",
            "modelled_fraction",
        ],
    );
    let (mu, k) = (0.6, 1.0 / rows[0][7]);
    let of = |c: f64| rows.iter().filter(move |r| r[0] == c);
    let q_star = |c: f64| k * of(c).map(|r| r[2].hypot(r[3])).fold(0.0, f64::max);
    let energy = |c: f64| k * of(c).map(|r| r[6]).sum::<f64>();
    let slides =
        |c: f64| of(c).any(|r| r[4] > 0.0 && r[5] == 0.0 && r[2].hypot(r[3]) >= 0.95 * mu * r[1]);
    assert!((1..=5).all(|c| slides(c as f64)), "every cycle slides as a whole");
    assert!(summary.contains("fretting regime: gross slip in all 5 computed cycles"), "{summary}");
    let got = numbers_after(
        &summary,
        "cycles 1 and 5 (full body; every computed cycle in cycles.csv): Q*",
    );
    let close = |a: f64, b: f64| ((a - b) / b).abs() < 1e-4;
    assert!(close(got[0], q_star(1.0)) && close(got[1], q_star(5.0)), "Q* {got:?}");
    assert!(close(got[6], energy(1.0)) && close(got[7], energy(5.0)), "energy {got:?}");
    let last = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name().unwrap().to_string_lossy().starts_with("surface_")
                && p.extension().unwrap() == "csv"
        })
        .max()
        .unwrap();
    let nodes = csv_columns(&last, &["x_m", "y_m", "wear_m"]);
    let depth = nodes.iter().map(|n| n[2]).fold(0.0, f64::max);
    let worn: Vec<&Vec<f64>> = nodes.iter().filter(|n| n[2] > 0.01 * depth).collect();
    let span = |lo: f64, hi: f64| hi - lo;
    let length = span(
        worn.iter().map(|n| n[0]).fold(f64::INFINITY, f64::min),
        worn.iter().map(|n| n[0]).fold(f64::NEG_INFINITY, f64::max),
    );
    let width = 2.0 * worn.iter().map(|n| n[1].abs()).fold(0.0, f64::max);
    let scar = numbers_after(&summary, "scar (wear gap above 1 % of its largest; full body):");
    assert!(
        close(scar[0], length) && close(scar[1], width) && close(scar[2], depth),
        "scar {scar:?} against {length:e}, {width:e}, {depth:e}"
    );
    assert!(summary.contains("Hertz, unworn (R = 1.0000e-2 m"), "{summary}");
}

/// An implausible scene (the flat's modulus in GPa, 70 instead of 70e9) is named by
/// `check` and, before it starts, by `run` (`fretting::plausibility`, whose unit test
/// covers each warning).
#[test]
fn check_and_run_warn_about_an_implausible_scene() {
    let dir = fresh("cli_plausible");
    std::fs::create_dir_all(&dir).unwrap();
    let ball = std::fs::read_to_string(example("ball_on_flat")).unwrap();
    let file = dir.join("gpa.toml");
    std::fs::write(
        &file,
        ball.replacen("young = 70e9 ", "young = 70 ", 1).replace("repeat = 50", "repeat = 1"),
    )
    .unwrap();
    let says = "warning: body.young = 7e1 Pa lies outside 1e8..1e12 Pa";
    let o = fretting(&["check", file.to_str().unwrap()]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(says),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = fretting(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
        "--quiet",
        "--stop-after",
        "1",
    ]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains(says),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Two runs started together into one folder never both write it (the folder's lock,
/// `output::lock`, and the refusal of a finished run): in each of 8 tries exactly one
/// exits 0, the other names the reason, and the history holds each increment once.
#[test]
fn two_runs_into_one_folder_never_mix() {
    for attempt in 0..8 {
        let dir = fresh(&format!("cli_race_{attempt}"));
        let d = dir.to_str().unwrap();
        let start = || {
            Command::new(env!("CARGO_BIN_EXE_fretting"))
                .args(["run", &scene(), "--out", d, "--quick", "--quiet"])
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (start(), start());
        let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let ok = [&a, &b].iter().filter(|o| o.status.success()).count();
        let refused = [&a, &b]
            .iter()
            .find(|o| !o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stderr).into_owned());
        assert_eq!(ok, 1, "try {attempt}: {ok} runs exited 0 ({refused:?})");
        let why = refused.unwrap();
        assert!(
            why.contains("another run is writing into this folder")
                || why.contains("the finished run of this scene"),
            "{why}"
        );
        let rows = history(&dir);
        let mut increments: Vec<&str> =
            rows.iter().skip(1).map(|l| l.split(',').next().unwrap()).collect();
        let n = increments.len();
        increments.dedup();
        assert_eq!(increments.len(), n, "try {attempt}: an increment written twice");
    }
}

/// Every template that `fretting help init` names is one `fretting init` writes, and the
/// scene it writes parses (a name in the help that the command did not know went
/// unnoticed once: "punch" against "punch-wear").
#[test]
fn every_template_the_help_names_is_written_and_parses() {
    let help = String::from_utf8_lossy(&fretting(&["help", "init"]).stdout).into_owned();
    let names: Vec<&str> = help
        .split_once("templates:")
        .expect("the help lists the templates")
        .1
        .split(',')
        .map(str::trim)
        .collect();
    assert!(names.len() >= 3 && names.contains(&"punch"), "{names:?}");
    let dir = fresh("cli_templates");
    for name in names {
        let o = fretting(&["init", name, dir.to_str().unwrap()]);
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let file = dir.join(format!("{name}.toml"));
        fretting::scene::Scene::from_file(&file).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}
