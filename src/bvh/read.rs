//! The BVH reader (nom): `HIERARCHY` with its joints, offsets and channels, then `MOTION` with frames.
//! Errors are located like the VRML reader's.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};

use crate::vrml::error::{ReadError, SyntaxError, SyntaxErrorKind, locate};
use crate::vrml::lex::{PErr, PResult, commit, expected, float64, hard, skip_ws};

/// A BVH channel: a translation or a rotation about one axis, in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Channel {
    fn from_name(s: &[u8]) -> Option<Channel> {
        Some(match s.to_ascii_lowercase().as_slice() {
            b"xposition" => Channel::Xposition,
            b"yposition" => Channel::Yposition,
            b"zposition" => Channel::Zposition,
            b"xrotation" => Channel::Xrotation,
            b"yrotation" => Channel::Yrotation,
            b"zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }

    pub fn axis(self) -> Vector3<f64> {
        match self {
            Channel::Xposition | Channel::Xrotation => Vector3::x(),
            Channel::Yposition | Channel::Yrotation => Vector3::y(),
            Channel::Zposition | Channel::Zrotation => Vector3::z(),
        }
    }

    pub fn is_rotation(self) -> bool {
        matches!(self, Channel::Xrotation | Channel::Yrotation | Channel::Zrotation)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub parent: Option<usize>,
    /// From the parent joint, in the file's units.
    pub offset: [f64; 3],
    /// In the order written: each joint has its own (CMU files mix ZYX and ZXY).
    pub channels: Vec<Channel>,
    /// Index of this joint's first channel within a frame.
    pub first_channel: usize,
    /// `End Site` offsets below this joint.
    pub end_sites: Vec<[f64; 3]>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    pub joints: Vec<Joint>,
    pub frame_time: f64,
    /// Channel values, frame after frame.
    pub values: Vec<f64>,
    pub channels_per_frame: usize,
}

impl Bvh {
    pub fn frames(&self) -> usize {
        self.values.len().checked_div(self.channels_per_frame).unwrap_or(0)
    }

    pub fn frame(&self, f: usize) -> &[f64] {
        &self.values[f * self.channels_per_frame..(f + 1) * self.channels_per_frame]
    }

    /// A joint's rotation and translation channels in frame `f`: rotations compose in the order written
    /// (`Zrotation Xrotation Yrotation` is Rz·Rx·Ry).
    pub fn local(&self, f: usize, j: usize) -> (UnitQuaternion<f64>, Vector3<f64>) {
        let joint = &self.joints[j];
        let vals = &self.frame(f)[joint.first_channel..joint.first_channel + joint.channels.len()];
        let mut r = UnitQuaternion::identity();
        let mut t = Vector3::zeros();
        for (c, v) in joint.channels.iter().zip(vals) {
            if c.is_rotation() {
                r *= UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_unchecked(c.axis()), v.to_radians());
            } else {
                t += c.axis() * *v;
            }
        }
        (r, t)
    }

    /// World positions of every joint in frame `f` (forward kinematics), in the file's units.
    pub fn world_positions(&self, f: usize) -> Vec<Vector3<f64>> {
        let mut rot: Vec<UnitQuaternion<f64>> = Vec::with_capacity(self.joints.len());
        let mut pos: Vec<Vector3<f64>> = Vec::with_capacity(self.joints.len());
        for (j, joint) in self.joints.iter().enumerate() {
            let (r, t) = self.local(f, j);
            let offset = Vector3::from(joint.offset) + t;
            match joint.parent {
                None => {
                    rot.push(r);
                    pos.push(offset);
                }
                Some(p) => {
                    pos.push(pos[p] + rot[p] * offset);
                    rot.push(rot[p] * r);
                }
            }
        }
        pos
    }

    /// Joint positions with every rotation zero: the rest pose the OFFSETs describe.
    pub fn rest_positions(&self) -> Vec<Vector3<f64>> {
        let mut pos: Vec<Vector3<f64>> = Vec::with_capacity(self.joints.len());
        for joint in &self.joints {
            let o = Vector3::from(joint.offset);
            pos.push(joint.parent.map(|p| pos[p] + o).unwrap_or(o));
        }
        pos
    }
}

pub fn read_file(path: &Path) -> Result<Bvh, ReadError> {
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_path_buf(), source })?;
    read_bytes(&bytes, Some(path))
}

pub fn read_bytes(src: &[u8], origin: Option<&Path>) -> Result<Bvh, ReadError> {
    let file: Option<PathBuf> = origin.map(Path::to_path_buf);
    parse(src).map(|(_, bvh)| bvh).map_err(|e| {
        let e = match e {
            nom::Err::Error(e) | nom::Err::Failure(e) => e,
            nom::Err::Incomplete(_) => {
                PErr { rest_len: 0, kind: SyntaxErrorKind::UnexpectedEof { expected: "more input".into() } }
            }
        };
        let (line, col, excerpt) = locate(src, src.len() - e.rest_len.min(src.len()));
        ReadError::Syntax(Box::new(SyntaxError { file, line, col, kind: e.kind, excerpt }))
    })
}

/// A keyword, case-insensitively, as a whole word.
fn keyword<'a>(i: &'a [u8], kw: &str) -> PResult<'a, ()> {
    let i = skip_ws(i);
    let n = kw.len();
    if i.len() >= n && i[..n].eq_ignore_ascii_case(kw.as_bytes()) && i.get(n).is_none_or(|b| b.is_ascii_whitespace()) {
        Ok((&i[n..], ()))
    } else {
        expected(i, &format!("`{kw}`"))
    }
}

fn word(i: &[u8]) -> PResult<'_, &[u8]> {
    let i = skip_ws(i);
    let n = i.iter().take_while(|b| !b.is_ascii_whitespace() && **b != b'{' && **b != b'}').count();
    if n == 0 { crate::vrml::lex::soft(i, "a word") } else { Ok((&i[n..], &i[..n])) }
}

/// The rest of the line, trimmed: joint names may hold any character but a line break.
fn rest_of_line(i: &[u8]) -> PResult<'_, String> {
    let i = skip_spaces(i);
    let n = i.iter().take_while(|b| **b != b'\n' && **b != b'\r').count();
    let name = String::from_utf8_lossy(&i[..n]).trim().to_string();
    if name.is_empty() {
        return expected(i, "a joint name");
    }
    Ok((&i[n..], name))
}

fn skip_spaces(i: &[u8]) -> &[u8] {
    let n = i.iter().take_while(|b| **b == b' ' || **b == b'\t').count();
    &i[n..]
}

fn number(i: &[u8]) -> PResult<'_, f64> {
    commit(float64(i), i, "a number")
}

fn parse(src: &[u8]) -> PResult<'_, Bvh> {
    let src_nobom = src.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(src);
    let (i, ()) = keyword(src_nobom, "HIERARCHY")?;
    let (i, ()) = keyword(i, "ROOT")?;
    let mut joints = Vec::new();
    let mut channels = 0;
    let (i, ()) = joint(i, None, &mut joints, &mut channels, 0)?;
    // Some files hold more than one ROOT; they share the MOTION section.
    let mut i = i;
    while keyword(i, "ROOT").is_ok() {
        let (r, ()) = keyword(i, "ROOT")?;
        let (r, ()) = joint(r, None, &mut joints, &mut channels, 0)?;
        i = r;
    }
    let (i, ()) = keyword(i, "MOTION")?;
    let (i, ()) = keyword(i, "Frames:")?;
    let at = skip_ws(i);
    let (i, frames) = number(i)?;
    if frames < 0.0 || frames.fract() != 0.0 {
        return expected(at, "a whole number of frames");
    }
    let (i, ()) = keyword(i, "Frame")?;
    let (i, ()) = keyword(i, "Time:")?;
    let at = skip_ws(i);
    let (mut i, frame_time) = number(i)?;
    if frame_time.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return expected(at, "a frame time above 0 seconds");
    }
    let frames = frames as usize;
    // Sized by what is there to read, not by what the header claims: a value takes two bytes at least.
    let mut values = Vec::with_capacity(frames.saturating_mul(channels).min(i.len() / 2));
    for f in 0..frames {
        for c in 0..channels {
            match float64(i) {
                Ok((r, v)) => {
                    values.push(v);
                    i = r;
                }
                // A number that reads as an infinity (which, stored, would make a scene no reader
                // takes back) is said as such.
                Err(e @ nom::Err::Failure(_)) => return Err(e),
                Err(_) => {
                    let what = if skip_ws(i).is_empty() {
                        format!("frame {} of {frames} (value {} of {channels})", f + 1, c + 1)
                    } else {
                        format!("a number (value {} of {channels} in frame {})", c + 1, f + 1)
                    };
                    return expected(i, &what);
                }
            }
        }
    }
    let rest = skip_ws(i);
    if !rest.is_empty() {
        return expected(rest, &format!("the end of the file after {frames} frames of {channels} values"));
    }
    Ok((rest, Bvh { joints, frame_time, values, channels_per_frame: channels }))
}

/// The longest chain of joints read. Stored, each joint is a level of VRML nesting, and the Humanoid,
/// the deepest joint's segment and shape, and an exported scene's own grouping add some: past this,
/// the stored model would nest deeper than the VRML reader's limit and could never be read back.
pub const MAX_CHAIN: usize = 190;

fn joint<'a>(
    i: &'a [u8],
    parent: Option<usize>,
    joints: &mut Vec<Joint>,
    channels: &mut usize,
    depth: usize,
) -> PResult<'a, ()> {
    if depth + 1 > MAX_CHAIN {
        return hard(i, SyntaxErrorKind::TooDeep { limit: MAX_CHAIN });
    }
    let (i, name) = rest_of_line(i)?;
    let (i, ()) = keyword(i, "{").or_else(|_| expected(i, "`{` after the joint name"))?;
    let (i, ()) = keyword(i, "OFFSET")?;
    let (i, x) = number(i)?;
    let (i, y) = number(i)?;
    let (i, z) = number(i)?;
    let (mut i, ()) = keyword(i, "CHANNELS")?;
    let at = skip_ws(i);
    let (r, n) = number(i)?;
    if !(0.0..=6.0).contains(&n) || n.fract() != 0.0 {
        return expected(at, "a channel count from 0 to 6");
    }
    i = r;
    let mut chans = Vec::new();
    for _ in 0..n as usize {
        let at = skip_ws(i);
        let (r, w) = commit(word(i), i, "a channel name")?;
        let Some(c) = Channel::from_name(w) else {
            return expected(at, "a channel (Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)");
        };
        chans.push(c);
        i = r;
    }
    let me = joints.len();
    joints.push(Joint {
        name,
        parent,
        offset: [x, y, z],
        first_channel: *channels,
        channels: chans.clone(),
        end_sites: Vec::new(),
    });
    *channels += chans.len();
    loop {
        let t = skip_ws(i);
        if t.first() == Some(&b'}') {
            return Ok((&t[1..], ()));
        }
        if keyword(t, "JOINT").is_ok() {
            let (r, ()) = keyword(t, "JOINT")?;
            let (r, ()) = joint(r, Some(me), joints, channels, depth + 1)?;
            i = r;
        } else if keyword(t, "End").is_ok() {
            let (r, ()) = keyword(t, "End")?;
            let (r, ()) = keyword(r, "Site")?;
            let (r, ()) = keyword(r, "{")?;
            let (r, ()) = keyword(r, "OFFSET")?;
            let (r, x) = number(r)?;
            let (r, y) = number(r)?;
            let (r, z) = number(r)?;
            let (r, ()) = keyword(r, "}")?;
            joints[me].end_sites.push([x, y, z]);
            i = r;
        } else {
            return expected(t, &format!("JOINT, End Site or `}}` closing joint {}", joints[me].name));
        }
    }
}
