//! STATUSTEXT: the one place a text becomes MAVLink messages (MAVLink 2 chunking with `id`
//! and `chunk_seq` for texts longer than 50 bytes).

use mavlink::dialects::common::{MavMessage, MavSeverity, STATUSTEXT_DATA};

/// A STATUSTEXT (text cut to 50 bytes at a character boundary).
pub fn statustext(severity: MavSeverity, text: &str) -> MavMessage {
    let mut end = text.len().min(50);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity,
        text: text[..end].into(),
        id: 0,
        chunk_seq: 0,
    })
}

/// A STATUSTEXT of any length as MAVLink 2 chunks: one message with `id` 0 if it fits in 50
/// bytes, else chunks of up to 50 bytes (cut at character boundaries) sharing `id` (non-zero)
/// with `chunk_seq` 0, 1, …, the last shorter than 50 bytes (an empty one if needed) so the
/// receiver knows the text ended.
pub fn statustext_chunks(severity: MavSeverity, text: &str, id: u16) -> Vec<MavMessage> {
    if text.len() <= 50 {
        return vec![statustext(severity, text)];
    }
    let id = id.max(1);
    let mut out = Vec::new();
    let mut rest = text;
    loop {
        let mut end = rest.len().min(50);
        while !rest.is_char_boundary(end) {
            end -= 1;
        }
        let (chunk, tail) = rest.split_at(end);
        out.push(MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: chunk.into(),
            id,
            chunk_seq: out.len().min(255) as u8,
        }));
        rest = tail;
        if chunk.len() < 50 || out.len() > 255 {
            return out;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_statustext_is_chunked_and_terminated() {
        let text = "x".repeat(100);
        let chunks = statustext_chunks(MavSeverity::MAV_SEVERITY_INFO, &text, 7);
        assert_eq!(chunks.len(), 3, "two full chunks and an empty terminator");
        let mut joined = String::new();
        for (i, m) in chunks.iter().enumerate() {
            let MavMessage::STATUSTEXT(s) = m else { panic!("not a statustext") };
            assert_eq!((s.id, usize::from(s.chunk_seq)), (7, i));
            joined.push_str(s.text.to_str().unwrap_or(""));
        }
        assert_eq!(joined, text);
        assert_eq!(statustext_chunks(MavSeverity::MAV_SEVERITY_INFO, "short", 7).len(), 1);
    }

    #[test]
    fn statustext_is_cut_at_fifty_bytes() {
        let MavMessage::STATUSTEXT(s) = statustext(MavSeverity::MAV_SEVERITY_INFO, &"é".repeat(40))
        else {
            panic!("wrong message")
        };
        assert_eq!(s.text.to_str().map(str::len).unwrap_or(0), 50);
    }
}
