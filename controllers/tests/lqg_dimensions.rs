//! Issue 25: a model whose matrices disagree in size is refused naming the one that does.

use controllers::lqg::{DesignError, LqgDesign, LqgPreset, LqgWeights, NominalModel};
use nalgebra::{DMatrix, DVector, RowDVector};

#[test]
fn the_dimension_error_names_the_mismatched_matrix() {
    let model = NominalModel {
        a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -0.1]),
        b: DVector::from_vec(vec![0.0, 1.0]),
        c: RowDVector::from_vec(vec![1.0, 0.0, 0.0]),
        u_max_v: 1.0,
    };
    let w = LqgWeights::preset(LqgPreset::TunedMemsLeg);
    let e = LqgDesign::new(&model, &w, 1e-3, 0.2).unwrap_err();
    assert!(matches!(e, DesignError::Dimension(_)), "{e:?}");
    let text = e.to_string();
    assert!(
        text.contains("C has length 3, not n = 2 (the rows of A)"),
        "{text}"
    );
    let w = LqgWeights {
        q_x: vec![1.0],
        ..w
    };
    let model = NominalModel {
        c: RowDVector::from_vec(vec![1.0, 0.0]),
        ..model
    };
    let text = LqgDesign::new(&model, &w, 1e-3, 0.2)
        .unwrap_err()
        .to_string();
    assert!(text.contains("q_x has length 1, not n = 2"), "{text}");
}
