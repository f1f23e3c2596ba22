//! `hexacal report --web DIR`: a folder that is the web app on one study — the site
//! `web/build.sh` built, the study's input files under `study/` (the page fetches them at
//! load), and the report beside them.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use hexacal::study::bundle::Bundle;

/// The files a built site has.
const SITE_FILES: [&str; 3] = ["index.html", "hexacal-web.js", "hexacal-web_bg.wasm"];

/// Checks that `dir` is new or empty and finds the site to copy (`site`, else the default
/// places); returns the site's folder.
pub fn check_target(dir: &Path, site: Option<&Path>) -> Result<PathBuf> {
    if dir.exists() {
        let empty = std::fs::read_dir(dir)
            .with_context(|| format!("--web {}: cannot read the folder", dir.display()))?
            .next()
            .is_none();
        if !empty {
            bail!(
                "--web {}: the folder is not empty; choose a new one (nothing was written)",
                dir.display()
            );
        }
    }
    let candidates: Vec<PathBuf> = match site {
        Some(s) => vec![s.to_path_buf()],
        None => {
            let beside_exe = std::env::current_exe()
                .ok()
                .and_then(|e| Some(e.parent()?.parent()?.join("web")));
            beside_exe
                .into_iter()
                .chain([PathBuf::from("target/web")])
                .collect()
        }
    };
    let site = candidates
        .iter()
        .find(|c| SITE_FILES.iter().all(|f| c.join(f).is_file()))
        .cloned()
        .with_context(|| {
            format!(
                "no built web app at {}: build it with web/build.sh, or name it with --site DIR",
                candidates
                    .iter()
                    .map(|c| c.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" or ")
            )
        })?;
    let index = site.join("index.html");
    let html = std::fs::read_to_string(&index)
        .with_context(|| format!("{}: cannot read", index.display()))?;
    if !html.contains(UNNAMED_STUDY) {
        bail!(
            "{}: no <meta name=\"hexacal-study\"> to name the study in (a site of another version?); rebuild it with web/build.sh",
            index.display()
        );
    }
    Ok(site)
}

/// The page's mark of the study it opens on, empty: the built-in one.
const UNNAMED_STUDY: &str = "<meta name=\"hexacal-study\" content=\"\">";

/// Copies the site's files into `dir`, its page naming the study, and writes the study's
/// bundle under `dir/study/`.
pub fn write_site(dir: &Path, site: &Path, bundle: &Bundle) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    for f in SITE_FILES.iter().filter(|f| **f != "index.html") {
        std::fs::copy(site.join(f), dir.join(f)).with_context(|| {
            format!(
                "{}: cannot copy into {}",
                site.join(f).display(),
                dir.display()
            )
        })?;
    }
    let index = site.join("index.html");
    let html = std::fs::read_to_string(&index)
        .with_context(|| format!("{}: cannot read", index.display()))?
        .replace(
            UNNAMED_STUDY,
            "<meta name=\"hexacal-study\" content=\"study/\">",
        );
    std::fs::write(dir.join("index.html"), html)
        .with_context(|| format!("{}: cannot write", dir.join("index.html").display()))?;
    bundle.write(&dir.join("study"))?;
    Ok(())
}
