//! The FMUs' sensors and estimator at the model level: a bad sensor parameter is refused by its
//! FMU name, and the controller's filter takes each sample once and counts a stale one refused.

use lyra_ffi::models::controller::{table as controller_table, ControllerModel};
use lyra_ffi::models::plant::{table as plant_table, PlantModel};
use lyra_ffi::models::Model;
use lyra_ffi::variables::index;

/// A sensor parameter out of its domain is refused by its FMU name and value, a tracker's by
/// its own (`st2_…` for the second); a tracker beyond `trackers` is not built, so its
/// parameters are not read.
#[test]
fn bad_sensor_parameters_are_refused_by_their_fmu_names() {
    for (name, value) in [
        ("st_rate", 0.0),
        ("gyro_rate", -1.0),
        ("st_noise_cross", f64::NAN),
        ("st_latency", -0.1),
        ("gyro_arw", -1e-6),
        ("st_exclusion_half_angle", 4.0),
        ("st2_rate", 0.0),
        ("st3_noise_about", -1.0),
        ("trackers", 4.0),
        ("trackers", 1.5),
    ] {
        let mut m = PlantModel::default();
        m.values_mut()[index(plant_table(), "sensors")] = 1.0;
        m.values_mut()[index(plant_table(), "trackers")] = 3.0;
        m.values_mut()[index(plant_table(), name)] = value;
        let e = m
            .initialise(0.0)
            .err()
            .unwrap_or_else(|| panic!("{name} = {value} taken"));
        assert!(
            e.to_string().starts_with(&format!("{name} = ")),
            "{name}: {e}"
        );
    }
    // A zero boresight names its vector.
    let mut m = PlantModel::default();
    m.values_mut()[index(plant_table(), "sensors")] = 1.0;
    for k in 1..=3 {
        m.values_mut()[index(plant_table(), &format!("st_boresight[{k}]"))] = 0.0;
    }
    let e = m.initialise(0.0).err().unwrap();
    assert!(e.to_string().starts_with("st_boresight = "), "{e}");
    // An exclusion of the Sun or the Moon needs a date the ephemerides hold, and one of the
    // Earth an orbit; an orbit inside the Earth, and an angle outside [0, π), are refused.
    // Each names the parameter to set.
    for (settings, named) in [
        (
            &[("st_sun_exclusion", 0.3), ("epoch_jd", 1.0e6)][..],
            "epoch_jd",
        ),
        (
            &[("st_moon_exclusion", 0.3), ("epoch_jd", 3.0e6)][..],
            "epoch_jd",
        ),
        (&[("st_earth_exclusion", 0.3)][..], "st_earth_exclusion"),
        (
            &[("st_moon_exclusion", 0.3), ("orbit_radius", 1.0e6)][..],
            "orbit_radius",
        ),
        (
            &[
                ("st_exclusion_half_angle", 0.3),
                ("orbit_inclination", f64::NAN),
            ][..],
            "orbit_inclination",
        ),
        (&[("st_sun_exclusion", -0.1)][..], "st_sun_exclusion"),
        (&[("st_moon_exclusion", 3.2)][..], "st_moon_exclusion"),
        (
            &[("st_earth_exclusion", f64::NAN)][..],
            "st_earth_exclusion",
        ),
    ] {
        let mut m = PlantModel::default();
        m.values_mut()[index(plant_table(), "sensors")] = 1.0;
        for (name, value) in settings {
            m.values_mut()[index(plant_table(), name)] = *value;
        }
        let e = m.initialise(0.0).expect_err("refused");
        assert!(
            e.to_string().starts_with(&format!("{named} = ")),
            "{named}: {e}"
        );
    }
    // All four cones on one tracker, with what they need, are taken; and any value of the
    // date and the orbit is taken and flown or refused, never a panic.
    let all_four = |m: &mut PlantModel| {
        m.values_mut()[index(plant_table(), "sensors")] = 1.0;
        for name in [
            "st_exclusion_half_angle",
            "st_sun_exclusion",
            "st_earth_exclusion",
            "st_moon_exclusion",
        ] {
            m.values_mut()[index(plant_table(), name)] = 0.3;
        }
        m.values_mut()[index(plant_table(), "orbit_radius")] = 7.0e6;
    };
    let mut m = PlantModel::default();
    all_four(&mut m);
    m.initialise(0.0).unwrap();
    for (name, value) in [
        ("epoch_jd", f64::NAN),
        ("epoch_jd", 2.46e6),
        ("orbit_radius", f64::INFINITY),
        ("orbit_radius", 1e300),
        ("orbit_radius", -7.0e6),
        ("orbit_inclination", 1e300),
        ("orbit_inclination", -1e300),
    ] {
        let mut m = PlantModel::default();
        all_four(&mut m);
        m.values_mut()[index(plant_table(), name)] = value;
        if m.initialise(0.0).is_ok() {
            for k in 0..10 {
                m.do_step(k as f64 * 0.1, 0.1).unwrap();
            }
        }
    }
    // With one tracker (the default) the second's parameters are not read.
    let mut m = PlantModel::default();
    m.values_mut()[index(plant_table(), "sensors")] = 1.0;
    m.values_mut()[index(plant_table(), "st2_rate")] = 0.0;
    m.initialise(0.0).unwrap();
}

fn set(m: &mut ControllerModel, name: &str, value: f64) {
    m.values_mut()[index(controller_table(), name)] = value;
}

fn get(m: &ControllerModel, name: &str) -> f64 {
    m.values()[index(controller_table(), name)]
}

/// The filter takes a tracker sample once, when its arrival is new, and counts one older
/// than its kept intervals as refused rather than failing the step.
#[test]
fn samples_are_taken_once_and_a_stale_one_is_counted_refused() {
    let mut m = ControllerModel::default();
    set(&mut m, "knowledge", 1.0);
    for (k, r) in [0, 4, 8].into_iter().zip([1e-10; 3]) {
        set(&mut m, &format!("st_R[{}]", k + 1), r);
    }
    m.initialise(0.0).unwrap();
    let sample = |m: &mut ControllerModel, epoch: f64, arrival: f64| {
        set(m, "st_valid", 1.0);
        set(m, "st_epoch", epoch);
        set(m, "st_arrival", arrival);
    };
    // Gyro samples at 0.1 s, a fresh tracker sample with each: taken once each, even when
    // the outputs are formed twice.
    for k in 1..=100 {
        let t = k as f64 * 0.1;
        set(&mut m, "gyro_t", t);
        sample(&mut m, t - 0.05, t);
        m.refresh_outputs().unwrap();
        m.refresh_outputs().unwrap();
    }
    assert_eq!(get(&m, "est_taken"), 100.0);
    assert_eq!(get(&m, "est_refused"), 0.0);
    // A sample describing t = 0.5 s arrives at 10.1 s: older than the 64 intervals kept.
    set(&mut m, "gyro_t", 10.1);
    sample(&mut m, 0.5, 10.1);
    m.refresh_outputs().unwrap();
    assert_eq!(get(&m, "est_taken"), 100.0);
    assert_eq!(get(&m, "est_refused"), 1.0);
    // A second tracker's sample is taken from its own inputs, and its arrival is its own:
    // one that goes back is refused by its name.
    for (k, r) in [0, 4, 8].into_iter().zip([1e-10; 3]) {
        set(&mut m, &format!("st2_R[{}]", k + 1), r);
    }
    set(&mut m, "gyro_t", 10.2);
    set(&mut m, "st2_valid", 1.0);
    set(&mut m, "st2_epoch", 10.15);
    set(&mut m, "st2_arrival", 10.2);
    m.refresh_outputs().unwrap();
    assert_eq!(get(&m, "est_taken"), 101.0);
    set(&mut m, "st2_arrival", 9.0);
    let e = m.refresh_outputs().err().unwrap();
    assert!(e.to_string().starts_with("st2_arrival = 9"), "{e}");
    set(&mut m, "st2_arrival", 10.2);
    // A gyro time that goes back is refused by name.
    set(&mut m, "gyro_t", 5.0);
    let e = m.refresh_outputs().err().unwrap();
    assert!(e.to_string().starts_with("gyro_t = 5"), "{e}");
}
