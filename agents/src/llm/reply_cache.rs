//! An exact reply cache for greedy decoding: at temperature 0 the same model, prompt,
//! schema and limits give the same reply, so a request whose body was sent before is
//! answered from here without reaching the server. Bounded: the oldest entry goes when
//! it is full, so it holds at most `reply_cache_entries` request bodies (a UAV request's
//! is about 3 kB) and their replies.

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};

use super::client::ChatReply;

/// The cache, shared by every clone of one client.
#[derive(Debug, Clone)]
pub struct ReplyCache {
    inner: Arc<Mutex<Entries>>,
}

/// The replies by request body, and the bodies in the order they came.
#[derive(Debug)]
struct Entries {
    capacity: usize,
    replies: HashMap<Arc<[u8]>, ChatReply>,
    order: VecDeque<Arc<[u8]>>,
}

impl ReplyCache {
    /// A cache for at most `capacity` replies.
    pub fn new(capacity: usize) -> ReplyCache {
        ReplyCache {
            inner: Arc::new(Mutex::new(Entries {
                capacity,
                replies: HashMap::new(),
                order: VecDeque::new(),
            })),
        }
    }

    /// The reply to a request with exactly this body, marked as served from the cache: the
    /// server processed none of its prompt and spent no time on it.
    pub fn get(&self, body: &[u8]) -> Option<ChatReply> {
        let entries = self.inner.lock().ok()?;
        let mut reply = entries.replies.get(body)?.clone();
        reply.from_cache = true;
        reply.uncached_tokens = Some(0);
        reply.cached_tokens = None;
        reply.server_prompt_ms = None;
        Some(reply)
    }

    /// Keeps `reply` for requests with this body, dropping the oldest entry when full.
    pub fn put(&self, body: &[u8], reply: &ChatReply) {
        let Ok(mut entries) = self.inner.lock() else {
            return;
        };
        if entries.capacity == 0 || entries.replies.contains_key(body) {
            return;
        }
        if entries.order.len() == entries.capacity
            && let Some(oldest) = entries.order.pop_front()
        {
            entries.replies.remove(&oldest);
        }
        let key: Arc<[u8]> = Arc::from(body);
        entries.order.push_back(Arc::clone(&key));
        entries.replies.insert(key, reply.clone());
    }

    /// Replies held now.
    pub fn len(&self) -> usize {
        self.inner.lock().map_or(0, |e| e.replies.len())
    }

    /// Whether it holds no reply.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reply(text: &str) -> ChatReply {
        ChatReply {
            content: text.into(),
            ..ChatReply::default()
        }
    }

    #[test]
    fn a_body_seen_before_is_served_and_the_oldest_goes_when_full() {
        let cache = ReplyCache::new(2);
        assert!(cache.get(b"a").is_none());
        cache.put(b"a", &reply("A"));
        cache.put(b"b", &reply("B"));
        let hit = cache.get(b"a").unwrap();
        assert_eq!((hit.content.as_str(), hit.from_cache), ("A", true));
        cache.put(b"c", &reply("C"));
        assert_eq!(cache.len(), 2);
        assert!(cache.get(b"a").is_none(), "the oldest entry went");
        assert_eq!(cache.get(b"c").unwrap().content, "C");
    }
}
