//! The web views in a real browser: headless Chromium driven through WebDriver.
//! Skipped loudly without Chromium, except under CI=true (see `support`).

mod monitor;
mod report;
mod support;
