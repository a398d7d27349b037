//! The Rapier scene and its motion as a binary glTF 2.0 file (`scene.glb`): one node per body
//! (bus, platform, wheels) with its shapes as meshes, and an animation of every node's
//! translation and rotation at the recorded samples, so any glTF viewer (Blender, three.js,
//! the Khronos sample viewer) replays the run. Frames: inertial axes, metres; glTF's +Y up is
//! not imposed (the inertial z axis stays z).

use lyra_controller::Attitude;
use lyra_plant::rapier::PartShape;
use lyra_plant::SceneBody;
use nalgebra::{Rotation3, Vector3};
use serde_json::json;

/// One recorded instant: time (s) and each body's origin and attitude.
pub use lyra_sim::recording::Frame;

/// Triangles of one shape at `centre`, body frame: (positions, indices).
fn mesh(shape: &PartShape, centre: &Vector3<f64>) -> (Vec<[f32; 3]>, Vec<u32>) {
    let mut p: Vec<Vector3<f64>> = Vec::new();
    let mut idx: Vec<u32> = Vec::new();
    match *shape {
        PartShape::Cuboid { half_extents: h } => {
            // Six faces, four corners each, so each face is flat.
            for axis in 0..3 {
                for sign in [-1.0, 1.0] {
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    let base = p.len() as u32;
                    for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                        let mut c = Vector3::zeros();
                        c[axis] = sign * h[axis];
                        c[u] = a * h[u];
                        c[v] = b * h[v];
                        p.push(c);
                    }
                    if sign > 0.0 {
                        idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
                    } else {
                        idx.extend([base, base + 2, base + 1, base, base + 3, base + 2]);
                    }
                }
            }
        }
        PartShape::Cylinder {
            axis,
            radius,
            half_height,
        } => {
            const N: u32 = 32;
            let rot = Rotation3::rotation_between(&Vector3::z(), &axis.normalize()).unwrap_or_else(
                || Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
            );
            let ring = |z: f64| -> Vec<Vector3<f64>> {
                (0..N)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / N as f64;
                        rot * Vector3::new(radius * a.cos(), radius * a.sin(), z)
                    })
                    .collect()
            };
            p.extend(ring(-half_height));
            p.extend(ring(half_height));
            p.push(rot * Vector3::new(0.0, 0.0, -half_height));
            p.push(rot * Vector3::new(0.0, 0.0, half_height));
            let (bottom, top) = (2 * N, 2 * N + 1);
            for k in 0..N {
                let n = (k + 1) % N;
                idx.extend([k, n, N + n, k, N + n, N + k]);
                idx.extend([bottom, n, k]);
                idx.extend([top, N + k, N + n]);
            }
        }
        PartShape::Ball { radius } => {
            const LAT: u32 = 12;
            const LON: u32 = 24;
            for i in 0..=LAT {
                let th = std::f64::consts::PI * i as f64 / LAT as f64;
                for j in 0..LON {
                    let ph = std::f64::consts::TAU * j as f64 / LON as f64;
                    p.push(
                        Vector3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()) * radius,
                    );
                }
            }
            for i in 0..LAT {
                for j in 0..LON {
                    let (a, b) = (i * LON + j, i * LON + (j + 1) % LON);
                    let (c, d) = (a + LON, b + LON);
                    idx.extend([a, c, b, b, c, d]);
                }
            }
        }
    }
    (
        p.iter()
            .map(|v| {
                let w = v + centre;
                [w.x as f32, w.y as f32, w.z as f32]
            })
            .collect(),
        idx,
    )
}

struct Buffer {
    bytes: Vec<u8>,
    views: Vec<serde_json::Value>,
    accessors: Vec<serde_json::Value>,
}

impl Buffer {
    /// Append data as a new buffer view and accessor; returns the accessor index.
    fn push(&mut self, data: &[u8], target: Option<u32>, accessor: serde_json::Value) -> usize {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        let mut view =
            json!({"buffer": 0, "byteOffset": self.bytes.len(), "byteLength": data.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.bytes.extend_from_slice(data);
        self.views.push(view);
        let mut a = accessor;
        a["bufferView"] = json!(self.views.len() - 1);
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn floats(
        &mut self,
        values: &[f32],
        kind: &str,
        with_bounds: Option<(Vec<f32>, Vec<f32>)>,
        target: Option<u32>,
    ) -> usize {
        let per = match kind {
            "SCALAR" => 1,
            "VEC3" => 3,
            _ => 4,
        };
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let mut a = json!({"componentType": 5126, "count": values.len() / per, "type": kind});
        if let Some((min, max)) = with_bounds {
            a["min"] = json!(min);
            a["max"] = json!(max);
        }
        self.push(&bytes, target, a)
    }
}

fn bounds(values: &[f32], per: usize) -> (Vec<f32>, Vec<f32>) {
    let mut min = vec![f32::MAX; per];
    let mut max = vec![f32::MIN; per];
    for chunk in values.chunks(per) {
        for k in 0..per {
            min[k] = min[k].min(chunk[k]);
            max[k] = max[k].max(chunk[k]);
        }
    }
    (min, max)
}

/// The binary glTF (GLB) of `bodies` moving through `frames`.
pub fn glb(bodies: &[SceneBody], frames: &[Frame]) -> Vec<u8> {
    let mut buf = Buffer {
        bytes: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let colours = |name: &str| -> [f64; 4] {
        if name == "bus" {
            [0.7, 0.7, 0.72, 1.0]
        } else if name == "platform" {
            [0.3, 0.5, 0.8, 1.0]
        } else {
            [0.95, 0.55, 0.1, 1.0]
        }
    };
    let mut meshes = Vec::new();
    let mut materials = Vec::new();
    let mut nodes = Vec::new();
    for (i, b) in bodies.iter().enumerate() {
        materials.push(json!({"name": b.name, "pbrMetallicRoughness": {"baseColorFactor": colours(&b.name), "metallicFactor": 0.2, "roughnessFactor": 0.6}}));
        let mut primitives = Vec::new();
        for (shape, centre) in &b.parts {
            let (pos, idx) = mesh(shape, centre);
            let flat: Vec<f32> = pos.iter().flatten().copied().collect();
            let b3 = bounds(&flat, 3);
            let pa = buf.floats(&flat, "VEC3", Some(b3), Some(34962));
            let ib: Vec<u8> = idx.iter().flat_map(|v| v.to_le_bytes()).collect();
            let ia = buf.push(
                &ib,
                Some(34963),
                json!({"componentType": 5125, "count": idx.len(), "type": "SCALAR"}),
            );
            primitives.push(json!({"attributes": {"POSITION": pa}, "indices": ia, "material": i}));
        }
        meshes.push(json!({"name": b.name, "primitives": primitives}));
        let (t0, q0) = frames
            .first()
            .and_then(|f| f.1.get(i).copied())
            .unwrap_or((Vector3::zeros(), Attitude::identity()));
        let q = q0.scalar_first();
        nodes.push(json!({
            "name": b.name,
            "mesh": i,
            "translation": [t0.x, t0.y, t0.z],
            "rotation": [q[1], q[2], q[3], q[0]],
        }));
    }
    let mut gltf = json!({
        "asset": {"version": "2.0", "generator": concat!("lyra ", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"name": "spacecraft", "nodes": (0..bodies.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
    });
    if frames.len() >= 2 {
        let times: Vec<f32> = frames.iter().map(|f| f.0 as f32).collect();
        let tb = bounds(&times, 1);
        let input = buf.floats(&times, "SCALAR", Some(tb), None);
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        for i in 0..bodies.len() {
            let tr: Vec<f32> = frames
                .iter()
                .flat_map(|f| {
                    let p = f.1.get(i).map_or(Vector3::zeros(), |x| x.0);
                    [p.x as f32, p.y as f32, p.z as f32]
                })
                .collect();
            let rot: Vec<f32> = frames
                .iter()
                .flat_map(|f| {
                    let q =
                        f.1.get(i)
                            .map_or(Attitude::identity(), |x| x.1)
                            .scalar_first();
                    [q[1] as f32, q[2] as f32, q[3] as f32, q[0] as f32]
                })
                .collect();
            let out_t = buf.floats(&tr, "VEC3", None, None);
            let out_r = buf.floats(&rot, "VEC4", None, None);
            samplers.push(json!({"input": input, "output": out_t, "interpolation": "LINEAR"}));
            channels.push(json!({"sampler": samplers.len() - 1, "target": {"node": i, "path": "translation"}}));
            samplers.push(json!({"input": input, "output": out_r, "interpolation": "LINEAR"}));
            channels.push(
                json!({"sampler": samplers.len() - 1, "target": {"node": i, "path": "rotation"}}),
            );
        }
        gltf["animations"] = json!([{"name": "run", "samplers": samplers, "channels": channels}]);
    }
    while !buf.bytes.len().is_multiple_of(4) {
        buf.bytes.push(0);
    }
    gltf["buffers"] = json!([{"byteLength": buf.bytes.len()}]);
    gltf["bufferViews"] = json!(buf.views);
    gltf["accessors"] = json!(buf.accessors);
    let mut text = serde_json::to_vec(&gltf).expect("the glTF document serialises");
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + 8 + buf.bytes.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&(buf.bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&buf.bytes);
    out
}
