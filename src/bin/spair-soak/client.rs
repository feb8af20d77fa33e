//! The soak's clients: each streams its rows over `reconnects + 1` connections
//! at full speed, a seeded fraction of them corrupt.

use crate::error::{io, SoakError};
use crate::{Opts, PERIOD_S};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::io::{BufWriter, Write};
use std::net::TcpStream;
use std::time::Instant;

/// What one connection of a client sent.
#[derive(Debug, Default)]
pub struct Connection {
    /// The client-side address (the server names the stream by it).
    pub local: String,
    /// Send time of row k (s since the soak's start), for the latency of its
    /// trace line.
    pub send_s: Vec<f64>,
}

/// What one client sent.
#[derive(Debug, Default)]
pub struct Sent {
    /// Valid rows.
    pub valid: u64,
    /// Corrupt rows.
    pub corrupt: u64,
    /// Its connections in order.
    pub connections: Vec<Connection>,
}

/// The time stamp of row `k` of a connection: the training rate, so the
/// monitor's sampling-period check passes (send times are kept apart).
pub fn stamp(k: usize) -> f64 {
    (k + 1) as f64 * PERIOD_S
}

/// The row a time stamp was written for ([`stamp`]'s inverse).
pub fn row_of(t: f64) -> Option<usize> {
    let k = (t / PERIOD_S).round() as i64 - 1;
    usize::try_from(k).ok()
}

/// One corrupt row of a few kinds the server must refuse (and go on).
fn corrupt_row(rng: &mut StdRng, t: f64, first: bool) -> String {
    // A time stamp that goes backwards is only wrong after a first row.
    match rng.random_range(0..if first { 4u32 } else { 5 }) {
        0 => format!("{t:.9},abc,0.5,reach\n"),
        1 => format!("{t:.9},0.5,reach\n"),
        2 => format!("{t:.9},NaN,0.5,reach\n"),
        3 => format!("{t:.9},\"0.5\",0.5,reach\n"),
        _ => "0.0,0.1,0.2,reach\n".to_string(), // time goes backwards
    }
}

/// One client's state while it streams.
struct Client<'a> {
    c: usize,
    addr: &'a str,
    o: &'a Opts,
    rng: StdRng,
    /// Rows sent over all connections so far.
    rows: u64,
    start: Instant,
    deadline: Instant,
    out: Sent,
}

/// Client `c`: its rows split into `reconnects + 1` connections at seeded
/// random points, sent until done or `deadline`.
pub fn client(
    c: usize,
    addr: &str,
    o: &Opts,
    start: Instant,
    deadline: Instant,
) -> Result<Sent, SoakError> {
    let mut rng = StdRng::seed_from_u64(o.seed.wrapping_mul(1000).wrapping_add(c as u64 + 1));
    let mut cuts: Vec<u64> = (0..o.reconnects)
        .map(|_| rng.random_range(0..=o.rows))
        .collect();
    cuts.push(o.rows);
    cuts.sort_unstable();
    let mut client = Client {
        c,
        addr,
        o,
        rng,
        rows: 0,
        start,
        deadline,
        out: Sent::default(),
    };
    for &end in &cuts {
        let conn = client.connection(end)?;
        client.out.connections.push(conn);
    }
    Ok(client.out)
}

impl Client<'_> {
    /// One connection: rows up to `end`, then a clean disconnect at a row
    /// boundary (everything sent must be read and counted).
    fn connection(&mut self, end: u64) -> Result<Connection, SoakError> {
        let c = self.c;
        let stream = TcpStream::connect(self.addr).map_err(io(format!("client {c}: connect")))?;
        let mut conn = Connection {
            local: stream
                .local_addr()
                .map_err(io(format!("client {c}: local address")))?
                .to_string(),
            send_s: Vec::new(),
        };
        let mut w = BufWriter::with_capacity(1 << 16, &stream);
        w.write_all(b"time,a,b,skill\n")
            .map_err(io(format!("client {c}: send")))?;
        let mut line = String::with_capacity(128);
        while self.rows < end && Instant::now() < self.deadline {
            self.row(conn.send_s.len(), &mut line);
            conn.send_s.push(self.start.elapsed().as_secs_f64());
            w.write_all(line.as_bytes())
                .map_err(io(format!("client {c}: send")))?;
            self.rows += 1;
        }
        w.flush().map_err(io(format!("client {c}: flush")))?;
        drop(w);
        let _ = stream.shutdown(std::net::Shutdown::Write);
        let mut sink = [0u8; 64];
        let _ = std::io::Read::read(&mut &stream, &mut sink);
        Ok(conn)
    }

    /// Row `k` of the current connection into `line`: corrupt with
    /// probability `--corrupt`, else a point of a slow sine and cosine.
    fn row(&mut self, k: usize, line: &mut String) {
        let t = stamp(k);
        line.clear();
        if self.rng.random::<f64>() < self.o.corrupt {
            line.push_str(&corrupt_row(&mut self.rng, t, k == 0));
            self.out.corrupt += 1;
        } else {
            let phase = (self.rows % 300) as f64 * 0.02;
            use std::fmt::Write as _;
            let _ = writeln!(line, "{t:.9},{:.5},{:.5},reach", phase.sin(), phase.cos());
            self.out.valid += 1;
        }
    }
}
