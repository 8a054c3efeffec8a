//! The base protocol of a language server on a byte stream: `Content-Length` framed JSON-RPC
//! messages. Unlike a plain reader it survives bad input: a frame that is not JSON, not a
//! message, or too large is answered with the JSON-RPC error (id `null`) and skipped.

use std::io::{self, BufRead, Read, Write};

use lsp_server::{ErrorCode, Message};

/// The largest message read (a 50 MB document fits; the compiler then refuses a model
/// over its own limit with a diagnostic).
pub const MAX_MESSAGE: usize = 256 << 20;

/// What one read gave.
pub enum Frame {
    Message(Message),
    /// A frame that was no message: the error to answer with.
    Bad(ErrorCode, String),
    /// End of input.
    Eof,
}

/// Read the next frame.
pub fn read(r: &mut impl BufRead) -> io::Result<Frame> {
    let mut length: Option<usize> = None;
    let mut saw_header = false;
    loop {
        let mut line = String::new();
        if read_line(r, &mut line)? == 0 {
            return Ok(Frame::Eof);
        }
        let line = line.trim_end_matches(['\r', '\n']);
        if line.is_empty() {
            if saw_header {
                break;
            }
            continue;
        }
        saw_header = true;
        if let Some((name, value)) = line.split_once(':') {
            if name.trim().eq_ignore_ascii_case("content-length") {
                length = value.trim().parse().ok();
            }
        } else {
            return Ok(Frame::Bad(
                ErrorCode::ParseError,
                format!("not a header line: {:?}", clip(line)),
            ));
        }
    }
    let Some(n) = length else {
        return Ok(Frame::Bad(
            ErrorCode::ParseError,
            "a message without a valid Content-Length header".into(),
        ));
    };
    if n > MAX_MESSAGE {
        io::copy(&mut r.take(n as u64), &mut io::sink())?;
        return Ok(Frame::Bad(
            ErrorCode::InvalidRequest,
            format!("a message of {n} bytes (the limit is {MAX_MESSAGE})"),
        ));
    }
    let mut body = vec![0; n];
    r.read_exact(&mut body)?;
    let value: serde_json::Value = match serde_json::from_slice(&body) {
        Ok(v) => v,
        Err(e) => {
            return Ok(Frame::Bad(
                ErrorCode::ParseError,
                format!("the message is not JSON: {e}"),
            ))
        }
    };
    match serde_json::from_value(value) {
        Ok(m) => Ok(Frame::Message(m)),
        Err(e) => Ok(Frame::Bad(
            ErrorCode::InvalidRequest,
            format!("not a JSON-RPC message: {e}"),
        )),
    }
}

/// A header line, read as bytes (a line that is not UTF-8 is read lossily, as garbage).
fn read_line(r: &mut impl BufRead, out: &mut String) -> io::Result<usize> {
    let mut bytes = Vec::new();
    let n = r.take(64 << 10).read_until(b'\n', &mut bytes)?;
    out.push_str(&String::from_utf8_lossy(&bytes));
    Ok(n)
}

fn clip(s: &str) -> String {
    s.chars().take(60).collect()
}

/// Write a message.
pub fn write(w: &mut impl Write, m: Message) -> io::Result<()> {
    m.write(w)
}

/// Write the error answer to a frame that was no message (`id` is `null`).
pub fn write_bad(w: &mut impl Write, code: ErrorCode, message: &str) -> io::Result<()> {
    let body = serde_json::json!({
        "jsonrpc": "2.0",
        "id": null,
        "error": { "code": code as i32, "message": message },
    })
    .to_string();
    write!(w, "Content-Length: {}\r\n\r\n{body}", body.len())?;
    w.flush()
}
