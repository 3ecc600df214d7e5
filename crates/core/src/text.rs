//! How inputs and numbers appear in messages: a quoted input is cut to [`MAX_QUOTED_CHARS`]
//! characters (a log with a 200 MB field must not be echoed), a number has a few significant digits
//! (never 300 digits, nor 0.019999999999999574).

/// The most characters of any input (a field, a name, a column) a message quotes.
pub const MAX_QUOTED_CHARS: usize = 60;

/// `text` cut to [`MAX_QUOTED_CHARS`] characters, with `…` when cut; control characters (a newline
/// would break the one-line message) are shown escaped.
pub fn quote(text: &str) -> String {
    clip(text, MAX_QUOTED_CHARS)
}

/// `text` cut to `max_chars` characters, with `…` when cut, control characters escaped.
pub fn clip(text: &str, max_chars: usize) -> String {
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == max_chars {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// A message from another library (a TOML or CSV parser) made fit for one line: every
/// `` `quoted` `` input in it cut by [`quote`], and the whole by [`clip`] to [`MAX_MESSAGE_CHARS`].
pub fn shorten_quotes(message: &str) -> String {
    let mut out = String::new();
    for (i, part) in message.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        if i % 2 == 1 {
            out.push_str(&quote(part));
        } else {
            out.push_str(part);
        }
    }
    clip(&out, MAX_MESSAGE_CHARS)
}

/// The longest message [`shorten_quotes`] and [`shorten_numbers`] leave.
pub const MAX_MESSAGE_CHARS: usize = 400;

/// `x` with 4 significant digits and no trailing zeros: `0.02`, `3600`, `1e-9`, `1.5e300`.
pub fn number(x: f64) -> String {
    significant(x, 4)
}

/// `x` with `digits` significant digits, without trailing zeros; plain from 1e-4 to below 1e7,
/// scientific outside.
pub fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = digits.max(1);
    let magnitude = x.abs().log10().floor() as i32;
    if (-4..=6).contains(&magnitude) {
        let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
        let text = format!("{x:.decimals$}");
        if text.contains('.') {
            return text.trim_end_matches('0').trim_end_matches('.').to_string();
        }
        return text;
    }
    let text = format!("{:.*e}", digits - 1, x);
    match text.split_once('e') {
        Some((mantissa, exponent)) if mantissa.contains('.') => format!(
            "{}e{exponent}",
            mantissa.trim_end_matches('0').trim_end_matches('.')
        ),
        _ => text,
    }
}

/// `text` with every number in it shortened by [`number`] and the whole cut to a few hundred
/// characters: for messages built elsewhere from `f64`'s `Display` (which prints 1e300 in full).
pub fn shorten_numbers(text: &str) -> String {
    let mut out = String::new();
    let mut chars = text.char_indices().peekable();
    let bytes = text.as_bytes();
    while let Some((start, c)) = chars.next() {
        let signed = c == '-'
            && bytes.get(start + 1).is_some_and(u8::is_ascii_digit)
            && !out.chars().last().is_some_and(char::is_alphanumeric);
        if !(c.is_ascii_digit() || signed)
            || out
                .chars()
                .last()
                .is_some_and(|p| p.is_alphabetic() || p == '_')
        {
            out.push(c);
            continue;
        }
        let mut end = start + c.len_utf8();
        while let Some(&(i, next)) = chars.peek() {
            let exponent_sign = matches!(next, '-' | '+') && matches!(bytes[i - 1], b'e' | b'E');
            if next.is_ascii_digit() || matches!(next, '.' | 'e' | 'E') || exponent_sign {
                end = i + next.len_utf8();
                chars.next();
            } else {
                break;
            }
        }
        let token = &text[start..end];
        // A sentence's full stop after a number is not part of it.
        let (body, tail) = match token.strip_suffix('.') {
            Some(body) => (body, "."),
            None => (token, ""),
        };
        match body.parse::<f64>() {
            Ok(value) if value.is_finite() => {
                out.push_str(&number(value));
                out.push_str(tail);
            }
            _ => out.push_str(token),
        }
    }
    clip(&out, MAX_MESSAGE_CHARS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_few_digits() {
        assert_eq!(number(0.019999999999999574), "0.02");
        assert_eq!(number(3600.0), "3600");
        assert_eq!(number(2_000_000.0), "2000000");
        assert_eq!(number(1e-9), "1e-9");
        assert_eq!(number(1.5e300), "1.5e300");
        assert_eq!(number(-0.25), "-0.25");
        assert_eq!(number(0.0), "0");
    }

    #[test]
    fn quoted_inputs_in_foreign_messages_are_cut() {
        let key = "k".repeat(20_000);
        let message = format!("unknown field `{key}`, expected one of `band`, `seed`");
        let short = shorten_quotes(&message);
        assert!(short.chars().count() <= MAX_MESSAGE_CHARS + 1, "{short}");
        assert!(short.ends_with("expected one of `band`, `seed`"), "{short}");
        assert_eq!(shorten_quotes("plain `x`"), "plain `x`");
    }

    #[test]
    fn quotes_are_short_and_on_one_line() {
        let long = "a".repeat(1000);
        assert_eq!(quote(&long).chars().count(), MAX_QUOTED_CHARS + 1);
        assert_eq!(quote("a\nb"), "a\\nb");
        assert_eq!(quote("x"), "x");
    }

    #[test]
    fn numbers_in_messages_are_shortened() {
        let huge = format!("band = [{}, {}]: give 1e-6 ≤ ω_min", 1e200, 1e201);
        assert_eq!(
            shorten_numbers(&huge),
            "band = [1e200, 1e201]: give 1e-6 ≤ ω_min"
        );
        assert_eq!(
            shorten_numbers("at ω_max = 2.9999999999999996 rad/s, max_iterations 500."),
            "at ω_max = 3 rad/s, max_iterations 500."
        );
        assert_eq!(shorten_numbers("x2 = -0.000001, s1"), "x2 = -1e-6, s1");
        assert_eq!(
            shorten_numbers("sample_period_s = 0.000000001"),
            "sample_period_s = 1e-9"
        );
    }
}
