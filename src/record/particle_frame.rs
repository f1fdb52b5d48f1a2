//! A frame's particles as `/particles/state` carries them, decoded field by field from the
//! point cloud's layout (so that files of any field set read back).

/// One frame's particles, as `/particles/state` carries them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleFrame {
    /// Simulated time, s.
    pub time: f64,
    /// Float64 fields by name (x, y, z, vx, …, radius), one value per particle.
    pub floats: Vec<(String, Vec<f64>)>,
    /// Integer fields by name (id, material), one value per particle.
    pub ints: Vec<(String, Vec<u32>)>,
}

impl ParticleFrame {
    /// Decodes a `/particles/state` point cloud: every float64 and uint32 field by its
    /// offset within the stride.
    pub fn decode(time: f64, data: &[u8]) -> Result<Self, String> {
        use foxglove::messages::{packed_element_field::NumericType, PointCloud};
        use foxglove::Decode;
        let pc = PointCloud::decode(data).map_err(|e| format!("a /particles/state message does not decode: {e}"))?;
        let stride = pc.point_stride as usize;
        if stride == 0 || pc.data.len() % stride != 0 {
            return Err(format!("a /particles/state message holds {} bytes, not a whole number of {stride}-byte points", pc.data.len()));
        }
        let n = pc.data.len() / stride;
        let mut f = ParticleFrame { time, ..Default::default() };
        for field in &pc.fields {
            let size = if field.r#type == NumericType::Float64 as i32 { 8 } else { 4 };
            if field.offset as usize + size > stride {
                return Err(format!("field '{}' at offset {} overruns the point stride {stride}", field.name, field.offset));
            }
            let at = |k: usize, size: usize| {
                let o = k * stride + field.offset as usize;
                pc.data.get(o..o + size).ok_or_else(|| format!("field '{}' overruns the point stride {stride}", field.name))
            };
            if field.r#type == NumericType::Float64 as i32 {
                let v = (0..n).map(|k| at(k, 8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))).collect::<Result<_, _>>()?;
                f.floats.push((field.name.clone(), v));
            } else if field.r#type == NumericType::Uint32 as i32 {
                let v = (0..n).map(|k| at(k, 4).map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))).collect::<Result<_, _>>()?;
                f.ints.push((field.name.clone(), v));
            }
        }
        Ok(f)
    }

    /// The float64 field `name`, if the frame has it.
    pub fn float(&self, name: &str) -> Option<&[f64]> {
        self.floats.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice())
    }

    /// How many particles.
    pub fn len(&self) -> usize {
        self.float("x").map_or(0, |x| x.len())
    }

    /// True when the frame holds no particle.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
