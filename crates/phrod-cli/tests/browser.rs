//! The report as a reader meets it: printed to PDF and photographed in headless Chromium.
//!
//! Chromium is found as `PHROD_BROWSER`, else `chromium` or `chromium-browser` on the path
//! (`.ci/run` installs Debian's). Without one the check says so and passes, unless
//! `PHROD_REQUIRE_BROWSER` is set, as `.ci/run` sets it after the install.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The browser to print with, if this machine has one.
fn browser() -> Option<PathBuf> {
    if let Some(b) = std::env::var_os("PHROD_BROWSER") {
        return Some(PathBuf::from(b));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|d| ["chromium", "chromium-browser"].map(|n| d.join(n)))
        .find(|p| p.is_file())
}

/// Run headless Chromium on `page` with `args`, at most two minutes.
fn chromium(browser: &Path, args: &[String], page: &Path) {
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-pdf-header-footer",
        ])
        .args(args)
        .arg(format!("file://{}", page.display()))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("starting the browser");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "chromium {args:?}: {status}");
            return;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium {args:?} did not end in 120 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The number of pages of a PDF: its page objects (`/Type /Page`, not `/Pages`).
fn pdf_pages(pdf: &[u8]) -> usize {
    let needle = b"/Type";
    (0..pdf.len().saturating_sub(needle.len()))
        .filter(|&i| &pdf[i..i + needle.len()] == needle)
        .filter(|&i| {
            let mut rest = pdf[i + needle.len()..]
                .iter()
                .skip_while(|c| c.is_ascii_whitespace());
            let name: Vec<u8> = rest
                .by_ref()
                .take_while(|c| c.is_ascii_alphanumeric() || **c == b'/')
                .copied()
                .collect();
            // the name after `/Type`: `/Page`, then a delimiter (not `/Pages`)
            name == b"/Page" || name.starts_with(b"/Page/")
        })
        .count()
}

/// Share of the pixels of a PNG screenshot that are not near white: a page that drew
/// nothing, or only its background, scores about 0.
fn inked_share(png_bytes: &[u8]) -> f64 {
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().expect("a PNG screenshot");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixels = &buf[..info.buffer_size()];
    let inked = pixels
        .chunks(channels)
        .filter(|p| p.iter().take(3).any(|&c| c < 200))
        .count();
    inked as f64 / (pixels.len() / channels) as f64
}

/// Print `out/report.html` to PDF as a reader would and photograph its top: every section
/// starts a page of its own (its `<h2 id=...>`), so the PDF has at least a page per section
/// and the opening pages; no section runs away over many pages; the first screen shows ink
/// (the title, the score and the contents), not a blank or broken page. The PDF and the
/// screenshot stay beside the report (`report.pdf`, `report_top.png`).
pub fn printed_as_a_reader_would(out: &Path) {
    let Some(browser) = browser() else {
        assert!(
            std::env::var_os("PHROD_REQUIRE_BROWSER").is_none(),
            "PHROD_REQUIRE_BROWSER is set but no chromium is on the path"
        );
        eprintln!("no chromium on this machine: the report's print check is skipped");
        return;
    };
    let page = out.join("report.html").canonicalize().unwrap();
    let html = std::fs::read_to_string(&page).unwrap();
    let sections = html.matches("<h2 id=").count();
    assert!(sections >= 10, "{sections} sections");
    let pdf = out.join("report.pdf");
    chromium(
        &browser,
        &[format!("--print-to-pdf={}", pdf.display())],
        &page,
    );
    let bytes = std::fs::read(&pdf).unwrap();
    assert!(bytes.starts_with(b"%PDF-"), "not a PDF");
    let pages = pdf_pages(&bytes);
    assert!(
        (sections + 1..=4 * sections).contains(&pages),
        "{pages} printed pages for {sections} sections"
    );
    let top = out.join("report_top.png");
    chromium(
        &browser,
        &[
            format!("--screenshot={}", top.display()),
            "--window-size=1200,1600".into(),
        ],
        &page,
    );
    let ink = inked_share(&std::fs::read(&top).unwrap());
    assert!(
        (0.005..0.5).contains(&ink),
        "the report's first screen has {:.1} % ink",
        100.0 * ink
    );
}

#[test]
fn pages_are_counted_from_page_objects_only() {
    let pdf = b"%PDF-1.4 1 0 obj << /Type /Pages /Kids [2 0 R 3 0 R] >> 2 0 obj << /Type /Page >> 3 0 obj <</Type/Page/Parent 1 0 R>>";
    assert_eq!(pdf_pages(pdf), 2);
}
