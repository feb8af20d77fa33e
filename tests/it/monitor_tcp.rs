//! `spair monitor run --listen`: a stalled client (half a row, then silence) and a
//! client that disconnects mid-row neither block nor break the others, and
//! nothing a client already sent is lost (its rows are processed, its alarms and
//! summary printed).

use serde_json::Value;
use spair::hmm::synthetic::switching_var;
use spair::introspect::{train, MonitorParams, Run};
use spair::signal::TimeSeries;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

fn run(seed: u64, n: usize, anomaly_at: Option<usize>) -> Run {
    let s = switching_var(seed, n, 2, 2, 60, 120);
    let mut data = s.data.clone();
    if let Some(a) = anomaly_at {
        for t in a..n {
            data[t * 2] += 6.0;
        }
    }
    let time: Vec<f64> = (0..n).map(|t| t as f64 * 0.01).collect();
    Run {
        name: format!("run{seed}"),
        series: TimeSeries::new(time, vec!["a".into(), "b".into()], data).unwrap(),
        skills: vec!["move".into(); n],
    }
}

/// Header and CSV rows of a run.
fn csv(r: &Run) -> (String, Vec<String>) {
    let rows = (0..r.series.len())
        .map(|t| {
            let v = r.series.row(t);
            format!(
                "{:.3},{},{},{}\n",
                r.series.time[t], v[0], v[1], r.skills[t]
            )
        })
        .collect();
    ("time,a,b,skill\n".into(), rows)
}

fn model_file(dir: &std::path::Path) -> std::path::PathBuf {
    let runs: Vec<Run> = (0..9).map(|i| run(100 + i, 500, None)).collect();
    let params = MonitorParams::default().hmm(
        spair::hmm::HdpVarHmmParams::monitoring()
            .iterations(30)
            .burn_in(10)
            .check()
            .expect("valid parameters"),
    );
    let model = train(&runs, &params).unwrap();
    let path = dir.join("monitor.json");
    spair::model_file::save(&path, &model).unwrap();
    path
}

/// Start a server; returns the child, its address and channels of its stdout and
/// stderr lines.
fn serve(
    model: &std::path::Path,
    clients: usize,
    timeout: f64,
) -> (Child, String, Receiver<String>, Receiver<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_spair"))
        .args(["monitor", "run", "--model"])
        .arg(model)
        .args(["--listen", "127.0.0.1:0", "--skill-column", "skill"])
        .args(["--max-clients", &clients.to_string()])
        .args(["--client-timeout", &timeout.to_string()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = |r: Box<dyn std::io::Read + Send>| {
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            for l in BufReader::new(r).lines().map_while(Result::ok) {
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        rx
    };
    let out = lines(Box::new(child.stdout.take().unwrap()));
    let err = lines(Box::new(child.stderr.take().unwrap()));
    let first: Value = serde_json::from_str(&err.recv().unwrap()).unwrap();
    assert_eq!(first["type"], "listening", "{first}");
    let addr = first["address"].as_str().unwrap().to_string();
    (child, addr, out, err)
}

/// Wait for the server to exit by itself (with a generous guard against a hang).
fn wait(child: &mut Child) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("server did not exit");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Every remaining line, after the server exited (the reader ends at EOF).
fn json_lines(rx: &Receiver<String>) -> Vec<Value> {
    rx.iter()
        .map(|l| serde_json::from_str(&l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

fn summary_of<'a>(lines: &'a [Value], client: &str) -> &'a Value {
    lines
        .iter()
        .find(|v| v["type"] == "summary" && v["client"] == client)
        .unwrap_or_else(|| panic!("no summary for {client}: {lines:?}"))
}

#[test]
fn stalled_and_disconnecting_clients_do_not_affect_others() {
    let dir = tempfile::tempdir().unwrap();
    let model = model_file(dir.path());
    let (mut child, addr, out, err) = serve(&model, 3, 60.0);

    // A: header, 5 rows and half a row, then silence (socket kept open).
    let (h, rows) = csv(&run(300, 500, None));
    let mut a = TcpStream::connect(&addr).unwrap();
    a.write_all(h.as_bytes()).unwrap();
    for r in &rows[..5] {
        a.write_all(r.as_bytes()).unwrap();
    }
    a.write_all(b"0.050,1.2").unwrap();
    a.flush().unwrap();
    let a_name = a.local_addr().unwrap().to_string();

    // B: 300 rows of an anomalous run (offset from row 150), half a row, gone.
    let (h, rows) = csv(&run(301, 500, Some(150)));
    let b_name = {
        let mut b = TcpStream::connect(&addr).unwrap();
        b.write_all(h.as_bytes()).unwrap();
        for r in &rows[..300] {
            b.write_all(r.as_bytes()).unwrap();
        }
        b.write_all(b"3.000,0.5").unwrap();
        b.local_addr().unwrap().to_string()
    };

    // C: a whole anomalous run, closed normally.
    let (h, rows) = csv(&run(302, 500, Some(250)));
    let mut c = TcpStream::connect(&addr).unwrap();
    let c_name = c.local_addr().unwrap().to_string();
    c.write_all(h.as_bytes()).unwrap();
    for r in &rows {
        c.write_all(r.as_bytes()).unwrap();
    }
    c.shutdown(std::net::Shutdown::Write).unwrap();

    // C is served completely while A is still connected and silent.
    let mut seen = Vec::new();
    while !seen
        .iter()
        .any(|v: &Value| v["type"] == "summary" && v["client"] == c_name.as_str())
    {
        let l = out
            .recv_timeout(Duration::from_secs(120))
            .expect("no summary for C");
        seen.push(serde_json::from_str(&l).unwrap());
    }
    assert!(
        !seen
            .iter()
            .any(|v| v["type"] == "summary" && v["client"] == a_name.as_str()),
        "the stalled client finished before the others: {seen:?}"
    );
    drop(a);
    drop(c);
    let status = wait(&mut child);
    seen.extend(json_lines(&out));
    let errors = json_lines(&err);

    let sc = summary_of(&seen, &c_name);
    assert_eq!(sc["processed"], 500, "{sc}");
    assert_eq!(sc["errors"], 0, "{sc}");
    let alarm = |client: &str| {
        seen.iter()
            .find(|v| v["type"] == "anomaly" && v["client"] == client)
            .and_then(|v| v["time"].as_f64())
    };
    let tc = alarm(&c_name).expect("C's anomaly not reported");
    assert!(tc >= 2.5, "C alarm at {tc} s, anomaly at 2.5 s");

    // B: every row it sent before leaving was processed, its alarm printed, and
    // the half row reported as an error.
    let sb = summary_of(&seen, &b_name);
    assert_eq!(sb["processed"], 300, "{sb}");
    assert_eq!(sb["errors"], 1, "{sb}");
    let tb = alarm(&b_name).expect("B's anomaly (before it disconnected) not reported");
    assert!((1.5..3.0).contains(&tb), "B alarm at {tb} s");
    assert!(
        errors
            .iter()
            .any(|e| e["client"] == b_name.as_str() && e["line"] == 302),
        "{errors:?}"
    );

    // A: its five rows count, the half row is an error, no alarm.
    let sa = summary_of(&seen, &a_name);
    assert_eq!(sa["processed"], 5, "{sa}");
    assert_eq!(sa["errors"], 1, "{sa}");
    assert!(alarm(&a_name).is_none());

    let shutdown = seen.last().unwrap();
    assert_eq!(shutdown["type"], "shutdown", "{shutdown}");
    assert_eq!(shutdown["alarms"], 2);
    assert_eq!(status.code(), Some(1), "exit code 1: alarms were raised");
}

#[test]
fn a_stalled_client_is_dropped_after_the_timeout_keeping_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let model = model_file(dir.path());
    let (mut child, addr, out, err) = serve(&model, 1, 0.5);
    let (h, rows) = csv(&run(303, 500, None));
    let mut a = TcpStream::connect(&addr).unwrap();
    a.write_all(h.as_bytes()).unwrap();
    for r in &rows[..40] {
        a.write_all(r.as_bytes()).unwrap();
    }
    a.write_all(b"0.400,0.1").unwrap();
    let a_name = a.local_addr().unwrap().to_string();
    // The socket stays open: only the server's timeout can end this client.
    let status = wait(&mut child);
    drop(a);
    let lines = json_lines(&out);
    let sa = summary_of(&lines, &a_name);
    assert_eq!(sa["processed"], 40, "{sa}");
    assert_eq!(sa["errors"], 1, "{sa}");
    let errors = json_lines(&err);
    assert!(
        errors.iter().any(|e| e["client"] == a_name.as_str()
            && e["reason"]
                .as_str()
                .is_some_and(|r| r.contains("read error"))),
        "{errors:?}"
    );
    assert_eq!(status.code(), Some(0), "no alarm on a nominal prefix");
}
