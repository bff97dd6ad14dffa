//! The web views in a real browser: headless Chromium driven through WebDriver, and the
//! tools that run the page's MediaPipe Hands there (`tools`).
//! Skipped loudly without Chromium, except under CI=true (see `support`).

mod monitor;
mod report;
mod support;
mod tools;
