//! What a force evaluation reports: contact counts and the largest overlap.

/// Per-step contact statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactStats {
    /// Particle–particle contacts.
    pub particle_contacts: usize,
    /// Particle–surface contacts.
    pub surface_contacts: usize,
    /// Largest overlap over the smaller radius, −.
    pub max_overlap_ratio: f64,
    /// Index of the particle with that overlap.
    pub worst_particle: usize,
}

impl ContactStats {
    /// The statistics of these rows and then `other`'s (their worst particle numbered
    /// alike): the counts added, the larger overlap kept (these on a tie).
    pub fn join(&mut self, other: ContactStats) {
        self.particle_contacts += other.particle_contacts;
        self.surface_contacts += other.surface_contacts;
        if other.max_overlap_ratio > self.max_overlap_ratio {
            (self.max_overlap_ratio, self.worst_particle) = (other.max_overlap_ratio, other.worst_particle);
        }
    }
}

/// The largest overlap ratio δ/r_min seen, and its particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Overlap {
    /// δ / r_min, −.
    pub ratio: f64,
    /// The particle's index.
    pub particle: usize,
}

impl Overlap {
    /// Keeps the larger of the two (self on a tie).
    #[inline]
    pub fn worse(self, other: Overlap) -> Overlap {
        if other.ratio > self.ratio {
            other
        } else {
            self
        }
    }

    /// Notes overlap `delta` (m) of particle i with the smaller radius `r_min` (m),
    /// dividing only when it may be larger.
    #[inline(always)]
    pub fn note(&mut self, delta: f64, r_min: f64, i: usize) {
        if delta > self.ratio * r_min {
            *self = self.worse(Overlap { ratio: delta / r_min, particle: i });
        }
    }
}

/// A run of the pair or surface stage: its touching contacts and largest overlap.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairStats {
    /// Touching contacts evaluated.
    pub contacts: usize,
    /// The largest overlap.
    pub worst: Overlap,
}

impl PairStats {
    /// Both runs together.
    pub fn and(self, other: PairStats) -> PairStats {
        PairStats { contacts: self.contacts + other.contacts, worst: self.worst.worse(other.worst) }
    }
}

impl ContactStats {
    /// Takes a stage's largest overlap if it is larger than the one held.
    pub fn note_worst(&mut self, worst: Overlap) {
        if worst.ratio > self.max_overlap_ratio {
            self.max_overlap_ratio = worst.ratio;
            self.worst_particle = worst.particle;
        }
    }
}
