//! Answers written out as their waypoints are built: a head, the waypoints a chunk at a time,
//! a tail. A plan's answer is never held whole (a 100 000-waypoint plan's JSON is 73 MB): the
//! body holds the [`Answer`] and the chunk being sent.

use std::convert::Infallible;

use axum::body::Body;
use futures_util::StreamExt;
use serde::Serialize;

use super::answer::Answer;

/// Waypoints written to one chunk of a body: about 180 KB of JSON, 0.3 ms of work between two
/// looks of the runtime at its other tasks.
const WAYPOINTS_PER_CHUNK: usize = 256;

/// How one waypoint is written: into the chunk, given the answer and the waypoint's index.
pub type WriteWaypoint = fn(&mut Vec<u8>, &mut Answer, usize);

/// What is written after the waypoints, given the answer once they all are written (a plan's
/// summary is known then).
pub type WriteTail = Box<dyn FnOnce(&mut Answer) -> Vec<u8> + Send>;

/// The chunks of a body: its head, its waypoints a chunk at a time, its tail.
struct Chunks {
    answer: Answer,
    head: Option<Vec<u8>>,
    /// The next waypoint to write.
    next: usize,
    separator: &'static [u8],
    write: WriteWaypoint,
    tail: Option<WriteTail>,
}

impl Iterator for Chunks {
    type Item = Vec<u8>;

    fn next(&mut self) -> Option<Vec<u8>> {
        if let Some(head) = self.head.take() {
            return Some(head);
        }
        let (from, n) = (self.next, self.answer.len());
        if from < n {
            self.answer.sent_before(from);
            let to = (from + WAYPOINTS_PER_CHUNK).min(n);
            let mut out = Vec::new();
            for k in from..to {
                if k > 0 {
                    out.extend_from_slice(self.separator);
                }
                (self.write)(&mut out, &mut self.answer, k);
            }
            self.next = to;
            return Some(out);
        }
        self.tail.take().map(|tail| tail(&mut self.answer))
    }
}

/// The body `head`, then each waypoint of `answer` by `write` (with `separator` before each
/// but the first), then `tail`. What is written is released from the plan, with its share of
/// the memory budget; the rest goes when the body is dropped: sent, or given up by the client.
pub fn body(
    answer: Answer,
    head: Vec<u8>,
    separator: &'static [u8],
    write: WriteWaypoint,
    tail: WriteTail,
) -> Body {
    let all = Chunks {
        answer,
        head: Some(head),
        next: 0,
        separator,
        write,
        tail: Some(tail),
    };
    let chunks = futures_util::stream::iter(all).then(|chunk| async {
        // Let the runtime's other tasks (a /healthz, another answer) run between chunks: to a
        // client that reads as fast as the loopback lets it, the connection would otherwise
        // write a whole answer, a quarter of a second of work, in one poll.
        tokio::task::yield_now().await;
        Ok::<_, Infallible>(chunk)
    });
    Body::from_stream(chunks)
}

/// The JSON of `value`, whose member `key` is an empty array, split where that array's elements
/// go: (all up to and including its `[`, the rest from its `]`). Serialised whole with the
/// elements in place, the value's text is the first part, the elements joined by commas, the
/// second part: serde_json writes members one after the other with nothing between them but
/// `,` and no whitespace.
pub fn around(value: &impl Serialize, key: &str) -> (Vec<u8>, Vec<u8>) {
    let mut whole = serde_json::to_vec(value).expect("an answer's head is JSON");
    // The first occurrence is the member: a quote inside a string value is escaped, so the text
    // `"key":[]` can only be a member's name and value.
    let member = format!("\"{key}\":[]");
    let at = whole
        .windows(member.len())
        .position(|w| w == member.as_bytes())
        .expect("the member is in the answer");
    let tail = whole.split_off(at + member.len() - 1);
    (whole, tail)
}

/// A waypoint's JSON, as `value` would be written inside an answer.
pub fn write_json(out: &mut Vec<u8>, value: &impl Serialize) {
    serde_json::to_writer(out, value).expect("a waypoint is JSON");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn around_splits_where_the_elements_go() {
        #[derive(Serialize)]
        struct Answer {
            names: Vec<String>,
            items: Vec<u32>,
            after: f64,
        }
        let with = |items: Vec<u32>| Answer {
            names: vec!["a\"items\":[]".into()],
            items,
            after: 0.5,
        };
        let (head, tail) = around(&with(Vec::new()), "items");
        let mut joined = head.clone();
        joined.extend_from_slice(b"1,2,3");
        joined.extend_from_slice(&tail);
        assert_eq!(joined, serde_json::to_vec(&with(vec![1, 2, 3])).unwrap());
        assert_eq!(tail, br#"],"after":0.5}"#);
    }
}
