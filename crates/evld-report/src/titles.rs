//! Figure titles that fit their width: the house size, smaller down to the tick labels'
//! size, then two lines, then shortened in the middle with "…".

use crate::style::{LABEL, TITLE};

/// A title and its size that fit `width_px`: the house size, smaller down to the tick
/// labels' for long titles (a long file name), then shortened in the middle with "…".
/// DejaVu Sans averages about half its size a character.
pub(crate) fn fitted_title(title: &str, width_px: u32) -> (String, u32) {
    let room = f64::from(width_px) * 0.94;
    let chars = title.chars().count().max(1) as f64;
    let size = (room / (0.5 * chars)).floor().clamp(f64::from(LABEL), f64::from(TITLE)) as u32;
    let fits = (room / (0.5 * f64::from(size))).floor() as usize;
    if title.chars().count() <= fits {
        return (title.to_owned(), size);
    }
    let keep = fits.saturating_sub(1) / 2;
    let head: String = title.chars().take(keep).collect();
    let tail: String = title.chars().skip(title.chars().count() - keep).collect();
    (format!("{head}…{tail}"), size)
}

/// A title in at most two lines that fit `width_px`: one line at the house size, or the
/// house size down to the tick labels' on one line, else two lines broken at " — " or a
/// space, else two lines with the second shortened in the middle with "…".
pub(crate) fn wrapped_title(title: &str, width_px: u32) -> (Vec<String>, u32) {
    let (one, size) = fitted_title(title, width_px);
    if one == title {
        return (vec![one], size);
    }
    let room = f64::from(width_px) * 0.94;
    let fits = |text: &str, size: u32| 0.5 * f64::from(size) * text.chars().count() as f64 <= room;
    let chars: Vec<char> = title.chars().collect();
    // The break nearest the middle: " — " first, else a space.
    let breaks = |pattern: &str| -> Vec<usize> { title.match_indices(pattern).map(|(i, _)| i).collect() };
    let mut candidates = breaks(" — ");
    if candidates.is_empty() {
        candidates = breaks(" ");
    }
    let middle = title.len() / 2;
    candidates.sort_by_key(|&i| i.abs_diff(middle));
    for size in [TITLE, u32::midpoint(TITLE, LABEL), LABEL] {
        for &at in &candidates {
            let (a, b) = (title[..at].trim_end(), title[at..].trim_start_matches([' ', '—']).trim_start());
            if fits(a, size) && fits(b, size) {
                return (vec![a.to_owned(), b.to_owned()], size);
            }
        }
    }
    // No break fits at the smallest size: the break nearest the middle, each line shortened
    // in its middle as needed; without a break, the first line as much as fits.
    if let Some(&at) = candidates.first() {
        let (a, b) = (title[..at].trim_end(), title[at..].trim_start_matches([' ', '—']).trim_start());
        return (vec![fitted_title(a, width_px).0, fitted_title(b, width_px).0], LABEL);
    }
    let per_line = (room / (0.5 * f64::from(LABEL))).floor() as usize;
    let head: String = chars.iter().take(per_line).collect();
    let rest: String = chars.iter().skip(per_line).collect();
    let (tail, _) = fitted_title(&rest, width_px);
    (vec![head, tail], LABEL)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_titles_shrink_then_shorten_to_fit() {
        assert_eq!(fitted_title("Power", 1600), ("Power".to_owned(), TITLE));
        let long = format!("Efficiency of the fitted model — {}.csv, thesis, 2 regions", "x".repeat(30));
        let (text, size) = fitted_title(&long, 1600);
        assert!((LABEL..TITLE).contains(&size) && text == long, "{size} {text}");
        let very_long = format!("Efficiency — {}.csv", "y".repeat(200));
        let (text, size) = fitted_title(&very_long, 1600);
        assert_eq!(size, LABEL);
        assert!(text.contains('…') && text.starts_with("Efficiency") && text.ends_with("yyy.csv"), "{text}");
        assert!(f64::from(size) * 0.5 * text.chars().count() as f64 <= 1600.0 * 0.94);
    }

    #[test]
    fn titles_too_long_for_a_line_wrap_onto_two_instead_of_being_cut() {
        assert_eq!(wrapped_title("Power", 1600), (vec!["Power".to_owned()], TITLE));
        let title = "Efficiency error (fitted − measured) — advisor_mc_ac59_grid.csv, poly3, 2 regions";
        let (lines, size) = wrapped_title(title, 900);
        assert_eq!(
            lines,
            vec!["Efficiency error (fitted − measured)", "advisor_mc_ac59_grid.csv, poly3, 2 regions"]
        );
        let (lines, _) = wrapped_title(title, 600);
        assert!(lines[0].starts_with("Efficiency error"), "{lines:?}");
        assert!(lines[1].starts_with("advisor_mc") && lines[1].contains('…'), "{lines:?}");
        assert!((LABEL..=TITLE).contains(&size));
        let (lines, _) = wrapped_title(&"z".repeat(400), 700);
        assert_eq!(lines.len(), 2);
        assert!(lines[1].contains('…'));
    }
}
