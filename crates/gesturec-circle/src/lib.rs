//! Circling selection of robot groups (issue 6). Work in progress.
