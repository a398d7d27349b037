//! The native C API: opaque handles over the same two models the FMUs use, for C programs that
//! want a plain library. Header: `ffi/include/lyra.h` (cbindgen; a test keeps it current).
//!
//! Every function returns a [`LyraStatus`]; on failure [`lyra_last_error`] gives the message for
//! the calling thread. No panic crosses this boundary: each entry catches it and returns
//! `LYRA_INTERNAL`.

use crate::models::controller::ControllerModel;
use crate::models::plant::PlantModel;
use crate::models::Model;
use crate::variables::index;
use std::cell::RefCell;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Result of a lyra C API call.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LyraStatus {
    /// Success.
    LyraOk = 0,
    /// An argument is null, out of range or not finite; see `lyra_last_error`.
    LyraInvalidArgument = 1,
    /// A computation failed (for example the plant's integrator); see `lyra_last_error`.
    LyraFailed = 2,
    /// An internal error (a caught panic); the handle must be destroyed.
    LyraInternal = 3,
}

/// Attitude, rate and wheel momentum of the body.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraBodyState {
    /// Attitude of the body relative to inertial, scalar first.
    pub q: [f64; 4],
    /// Body rate, body axes, rad/s.
    pub w: [f64; 3],
    /// Wheel momentum relative to the body, body axes, N·m·s.
    pub h: [f64; 3],
}

/// Parameters of a controller (the LyraController FMU's parameters, same defaults).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LyraControllerConfig {
    /// Inertia tensor, row-major, kg·m².
    pub inertia: [f64; 9],
    /// 0 = quaternion law (1.6), 1 = DCM law (1.5), 2 = MRP law.
    pub law: i32,
    /// Quaternion attitude gain, N·m.
    pub k_q: f64,
    /// DCM attitude gain, N·m.
    pub k_a: f64,
    /// Rate gain of the quaternion and DCM laws, N·m·s.
    pub k_w: f64,
    /// MRP attitude gain, N·m.
    pub k: f64,
    /// MRP rate gain, N·m·s.
    pub p: f64,
    /// Wheel torque limit, N·m.
    pub m0: f64,
    /// Wheel momentum limit, N·m·s.
    pub h_max: f64,
    /// Control period the momentum limit plans for, s.
    pub hold: f64,
}

/// Parameters of a plant (the LyraPlant FMU's parameters, same defaults).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LyraPlantConfig {
    /// Inertia tensor with the wheels locked, row-major, kg·m².
    pub inertia: [f64; 9],
    /// Initial state.
    pub initial: LyraBodyState,
    /// Axial inertia of each of the three wheels (along the body axes), kg·m².
    pub wheel_inertia: f64,
    /// RK4 step, s; each step's duration must be a whole number of them.
    pub dt: f64,
}

/// What a controller step returns.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraControllerOutput {
    /// Wheel momentum rate command, limits applied, body axes, N·m.
    pub hdot: [f64; 3],
    /// Control torque before the limits, body axes, N·m.
    pub m_ctrl: [f64; 3],
    /// The law's Lyapunov function, J.
    pub v: f64,
    /// Attitude error angle, rad.
    pub err_angle: f64,
}

/// Opaque controller handle.
pub struct LyraController(ControllerModel);
/// Opaque plant handle.
pub struct LyraPlant(PlantModel);

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(message: &str) {
    let c = CString::new(message.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

fn guarded(f: impl FnOnce() -> Result<(), (LyraStatus, String)>) -> LyraStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => LyraStatus::LyraOk,
        Ok(Err((status, message))) => {
            set_error(&message);
            status
        }
        Err(_) => {
            set_error("internal error (panic) inside lyra");
            LyraStatus::LyraInternal
        }
    }
}

fn invalid(message: impl Into<String>) -> (LyraStatus, String) {
    (LyraStatus::LyraInvalidArgument, message.into())
}

fn set(model: &mut dyn Model, name: &str, values: &[f64]) -> Result<(), (LyraStatus, String)> {
    let at = index(model.table(), name);
    for (k, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(invalid(format!(
                "{} = {v} is not finite",
                model.table()[at + k].name
            )));
        }
    }
    model.values_mut()[at..at + values.len()].copy_from_slice(values);
    Ok(())
}

fn get(model: &dyn Model, name: &str, out: &mut [f64]) {
    let at = index(model.table(), name);
    out.copy_from_slice(&model.values()[at..at + out.len()]);
}

/// lyra's version as a NUL-terminated string with static lifetime (never free it).
#[no_mangle]
pub extern "C" fn lyra_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}

/// The message of the last failed call on this thread (empty if none). Valid until the next
/// failing call on the same thread; never free it.
#[no_mangle]
pub extern "C" fn lyra_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// The default controller parameters (those of the FMU).
#[no_mangle]
pub extern "C" fn lyra_controller_default_config() -> LyraControllerConfig {
    let m = ControllerModel::default();
    let v = |name: &str| m.values()[index(m.table(), name)];
    let mut inertia = [0.0; 9];
    get(&m, "J[1,1]", &mut inertia);
    LyraControllerConfig {
        inertia,
        law: v("law") as i32,
        k_q: v("k_q"),
        k_a: v("k_a"),
        k_w: v("k_w"),
        k: v("K"),
        p: v("P"),
        m0: v("M0"),
        h_max: v("H_max"),
        hold: v("hold"),
    }
}

/// Create a controller. On success `*out` holds a handle to free with
/// `lyra_controller_destroy`.
///
/// # Safety
/// `config` and `out` must be valid pointers.
#[no_mangle]
pub unsafe extern "C" fn lyra_controller_create(
    config: *const LyraControllerConfig,
    out: *mut *mut LyraController,
) -> LyraStatus {
    guarded(|| {
        let (Some(c), false) = (config.as_ref(), out.is_null()) else {
            return Err(invalid("lyra_controller_create: null argument"));
        };
        let mut m = ControllerModel::default();
        set(&mut m, "J[1,1]", &c.inertia)?;
        set(&mut m, "law", &[c.law as f64])?;
        for (name, v) in [
            ("k_q", c.k_q),
            ("k_a", c.k_a),
            ("k_w", c.k_w),
            ("K", c.k),
            ("P", c.p),
            ("M0", c.m0),
            ("H_max", c.h_max),
            ("hold", c.hold),
        ] {
            set(&mut m, name, &[v])?;
        }
        m.initialise(0.0).map_err(|e| invalid(e.to_string()))?;
        *out = Box::into_raw(Box::new(LyraController(m)));
        Ok(())
    })
}

/// One controller sample: the law and the wheel realisation for this state and reference.
/// `q_ref` (scalar first), `w_ref` and `dw_ref` (reference axes) and `m_ext` (the modelled
/// torque to cancel) may be null for an inertial identity reference and no torque.
///
/// # Safety
/// `ctrl`, `state` and `out` must be valid; the optional arrays, when not null, must hold 4, 3, 3
/// and 3 doubles.
#[no_mangle]
pub unsafe extern "C" fn lyra_controller_step(
    ctrl: *mut LyraController,
    state: *const LyraBodyState,
    q_ref: *const f64,
    w_ref: *const f64,
    dw_ref: *const f64,
    m_ext: *const f64,
    out: *mut LyraControllerOutput,
) -> LyraStatus {
    guarded(|| {
        let (Some(ctrl), Some(s), Some(out)) = (ctrl.as_mut(), state.as_ref(), out.as_mut()) else {
            return Err(invalid("lyra_controller_step: null argument"));
        };
        let m = &mut ctrl.0;
        set(m, "q[1]", &s.q)?;
        set(m, "w[1]", &s.w)?;
        set(m, "h[1]", &s.h)?;
        let optional = |p: *const f64, n: usize, default: &[f64]| -> Vec<f64> {
            if p.is_null() {
                default.to_vec()
            } else {
                std::slice::from_raw_parts(p, n).to_vec()
            }
        };
        set(m, "q_ref[1]", &optional(q_ref, 4, &[1.0, 0.0, 0.0, 0.0]))?;
        set(m, "w_ref[1]", &optional(w_ref, 3, &[0.0; 3]))?;
        set(m, "dw_ref[1]", &optional(dw_ref, 3, &[0.0; 3]))?;
        set(m, "m_ext[1]", &optional(m_ext, 3, &[0.0; 3]))?;
        m.refresh_outputs().map_err(|e| invalid(e.to_string()))?;
        get(m, "hdot[1]", &mut out.hdot);
        get(m, "m_ctrl[1]", &mut out.m_ctrl);
        let (mut v, mut e) = ([0.0], [0.0]);
        get(m, "V", &mut v);
        get(m, "err_angle", &mut e);
        out.v = v[0];
        out.err_angle = e[0];
        Ok(())
    })
}

/// Free a controller (null is ignored).
///
/// # Safety
/// `ctrl` must come from `lyra_controller_create` and not be used afterwards.
#[no_mangle]
pub unsafe extern "C" fn lyra_controller_destroy(ctrl: *mut LyraController) {
    if !ctrl.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(ctrl))));
    }
}

/// The default plant parameters (those of the FMU).
#[no_mangle]
pub extern "C" fn lyra_plant_default_config() -> LyraPlantConfig {
    let m = PlantModel::default();
    let mut c = LyraPlantConfig {
        inertia: [0.0; 9],
        initial: LyraBodyState::default(),
        wheel_inertia: 0.0,
        dt: 0.0,
    };
    get(&m, "J[1,1]", &mut c.inertia);
    get(&m, "q0[1]", &mut c.initial.q);
    get(&m, "w0[1]", &mut c.initial.w);
    get(&m, "h0[1]", &mut c.initial.h);
    let (mut ia, mut dt) = ([0.0], [0.0]);
    get(&m, "wheel_inertia", &mut ia);
    get(&m, "dt", &mut dt);
    c.wheel_inertia = ia[0];
    c.dt = dt[0];
    c
}

/// Create a plant at t = 0 in its initial state.
///
/// # Safety
/// `config` and `out` must be valid pointers.
#[no_mangle]
pub unsafe extern "C" fn lyra_plant_create(
    config: *const LyraPlantConfig,
    out: *mut *mut LyraPlant,
) -> LyraStatus {
    guarded(|| {
        let (Some(c), false) = (config.as_ref(), out.is_null()) else {
            return Err(invalid("lyra_plant_create: null argument"));
        };
        let mut m = PlantModel::default();
        set(&mut m, "J[1,1]", &c.inertia)?;
        set(&mut m, "q0[1]", &c.initial.q)?;
        set(&mut m, "w0[1]", &c.initial.w)?;
        set(&mut m, "h0[1]", &c.initial.h)?;
        set(&mut m, "wheel_inertia", &[c.wheel_inertia])?;
        set(&mut m, "dt", &[c.dt])?;
        m.initialise(0.0).map_err(|e| invalid(e.to_string()))?;
        *out = Box::into_raw(Box::new(LyraPlant(m)));
        Ok(())
    })
}

/// Advance the plant by `duration` seconds with `hdot` (wheel momentum rate, N·m) and `m_dist`
/// (external torque, N·m; null for none) held, body axes; write the new state to `out`.
///
/// # Safety
/// `plant`, `hdot` (3 doubles) and `out` must be valid; `m_dist` null or 3 doubles.
#[no_mangle]
pub unsafe extern "C" fn lyra_plant_step(
    plant: *mut LyraPlant,
    duration: f64,
    hdot: *const f64,
    m_dist: *const f64,
    out: *mut LyraBodyState,
) -> LyraStatus {
    guarded(|| {
        let (Some(p), false, Some(out)) = (plant.as_mut(), hdot.is_null(), out.as_mut()) else {
            return Err(invalid("lyra_plant_step: null argument"));
        };
        if !(duration.is_finite() && duration > 0.0) {
            return Err(invalid(format!(
                "lyra_plant_step: duration = {duration} must be positive"
            )));
        }
        let m = &mut p.0;
        set(m, "hdot[1]", std::slice::from_raw_parts(hdot, 3))?;
        let dist = if m_dist.is_null() {
            [0.0; 3]
        } else {
            [*m_dist, *m_dist.add(1), *m_dist.add(2)]
        };
        set(m, "m_dist[1]", &dist)?;
        m.do_step(0.0, duration)
            .map_err(|e| (LyraStatus::LyraFailed, e.to_string()))?;
        get(m, "q[1]", &mut out.q);
        get(m, "w[1]", &mut out.w);
        get(m, "h[1]", &mut out.h);
        Ok(())
    })
}

/// Free a plant (null is ignored).
///
/// # Safety
/// `plant` must come from `lyra_plant_create` and not be used afterwards.
#[no_mangle]
pub unsafe extern "C" fn lyra_plant_destroy(plant: *mut LyraPlant) {
    if !plant.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(plant))));
    }
}
