//! A tiny glob for `diff --topic`: `*` matches any run of characters (slashes included, so
//! `/gauges/*` takes every gauge), `?` exactly one character; everything else is literal.

pub fn matches(pattern: &str, text: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let t: Vec<char> = text.chars().collect();
    // Iterative matcher with backtracking to the last `*`.
    let (mut pi, mut ti) = (0usize, 0usize);
    let mut star: Option<(usize, usize)> = None;
    while ti < t.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == t[ti]) {
            pi += 1;
            ti += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some((pi, ti));
            pi += 1;
        } else if let Some((sp, st)) = star {
            pi = sp + 1;
            ti = st + 1;
            star = Some((sp, st + 1));
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == '*' {
        pi += 1;
    }
    pi == p.len()
}

#[cfg(test)]
mod tests {
    use super::matches;

    #[test]
    fn globs() {
        assert!(matches("/gauges/*", "/gauges/W1"));
        assert!(matches("*", "/energy"));
        assert!(matches("/gauges/W?", "/gauges/W2"));
        assert!(!matches("/gauges/W?", "/gauges/W12"));
        assert!(matches("/*s*", "/surface"));
        assert!(!matches("/flap", "/flapx"));
        assert!(matches("*a*b", "xaxxb"));
        assert!(!matches("*a*b", "xaxxbc"));
    }
}
