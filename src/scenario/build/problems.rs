//! The one problem collector every section reports into: each problem with its field
//! path and the line it sits on.

use crate::error::InputError;
use crate::math::vec3;
use crate::scenario::line_of;
use crate::scenario::spec::Triple;
use std::path::Path;

/// The problems found so far in `src` (read from `file`), in the order they were found.
pub(super) struct Problems<'a> {
    pub(super) file: &'a Path,
    pub(super) src: &'a str,
    pub(super) list: Vec<InputError>,
}

impl Problems<'_> {
    /// Reports `message` at field `path` (its line looked up in the source).
    pub(super) fn add(&mut self, path: impl Into<String>, message: impl Into<String>) {
        let path = path.into();
        let line = line_of(self.src, &path);
        self.list.push(InputError { file: self.file.into(), line, column: None, path, message: message.into() });
    }
    /// A number that must be finite and above zero.
    pub(super) fn positive(&mut self, path: impl Into<String>, x: f64) {
        if !x.is_finite() {
            self.add(path, format!("must be a finite number, got {x}"));
        } else if x <= 0.0 {
            self.add(path, format!("must be positive, got {x}"));
        }
    }
    /// A box given by its corners: both finite, `max` above `min` on every axis.
    pub(super) fn bounds(&mut self, path: &str, min: Triple, max: Triple) {
        self.finite(format!("{path}.min"), min);
        self.finite(format!("{path}.max"), max);
        if !(max.0 > min.0 && max.1 > min.1 && max.2 > min.2) {
            self.add(path, "max must exceed min in x, y and z");
        }
    }

    /// A point or vector whose three components must be finite.
    pub(super) fn finite(&mut self, path: impl Into<String>, t: Triple) {
        if !(t.0.is_finite() && t.1.is_finite() && t.2.is_finite()) {
            self.add(path, format!("must be finite, got ({}, {}, {})", t.0, t.1, t.2));
        }
    }
    /// A direction: finite and not zero.
    pub(super) fn direction(&mut self, path: impl Into<String>, t: Triple) {
        let path = path.into();
        let v = vec3(t);
        if !v.is_finite() {
            self.add(path, format!("must be finite, got ({}, {}, {})", t.0, t.1, t.2));
        } else if v.length() < 1e-12 {
            self.add(path, "must be a non-zero direction");
        }
    }
}
