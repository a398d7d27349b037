//! The FMI 3.0 arrays over the variable tables (`lyra_ffi::fmi3::variables`).

use lyra_ffi::fmi2::Fmu;
use lyra_ffi::fmi3::variables::{array_variables, fmi3_type, split_indices};

#[test]
fn element_names_split_into_the_array_and_its_indices() {
    assert_eq!(split_indices("q[2]"), ("q".into(), vec![2]));
    assert_eq!(split_indices("J[1,3]"), ("J".into(), vec![1, 3]));
    assert_eq!(split_indices("der(q[4])"), ("der(q)".into(), vec![4]));
    assert_eq!(split_indices("law"), ("law".into(), vec![]));
}

#[test]
fn every_table_element_belongs_to_exactly_one_array_variable_in_order() {
    for fmu in Fmu::ALL {
        let table = fmu.table();
        let vars = array_variables(table);
        let covered: Vec<usize> = vars.iter().flat_map(|v| v.elements()).collect();
        assert_eq!(covered, (0..table.len()).collect::<Vec<_>>());
        for v in &vars {
            // One type, causality and variability per array, and its elements' names are
            // the array's with the indices FMI 3.0's row-major order gives them.
            let first = &table[v.first];
            for (k, e) in v.elements().enumerate() {
                let element = &table[e];
                assert_eq!(fmi3_type(element), fmi3_type(first));
                assert_eq!(element.causality, first.causality);
                assert_eq!(element.variability, first.variability);
                let (name, indices) = split_indices(&element.name);
                assert_eq!(name, v.name);
                let expected: Vec<usize> = match v.dimensions.as_slice() {
                    [] => vec![],
                    [_] => vec![k + 1],
                    [_, cols] => vec![k / cols + 1, k % cols + 1],
                    _ => unreachable!("the tables have at most matrices"),
                };
                assert_eq!(indices, expected, "{}", element.name);
            }
        }
    }
    let plant = array_variables(Fmu::Plant.table());
    let q = plant.iter().find(|v| v.name == "q").expect("q");
    assert_eq!(q.dimensions, vec![4]);
    let j = plant.iter().find(|v| v.name == "J").expect("J");
    assert_eq!(j.dimensions, vec![3, 3]);
}
