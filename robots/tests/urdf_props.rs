//! Properties of arms read from random URDF chains: forward kinematics
//! equals the product of the joint transforms written in the file, and
//! inverse kinematics of FK(q) returns a configuration with the same FK.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use proptest::prelude::*;
use robots::{Arm, IkConfig};

#[derive(Clone, Debug)]
struct J {
    kind: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
}

fn joint() -> impl Strategy<Value = J> {
    (
        prop_oneof![
            Just("revolute"),
            Just("continuous"),
            Just("prismatic"),
            Just("fixed")
        ],
        prop::array::uniform3(-0.5f64..0.5),
        prop::array::uniform3(-3.2f64..3.2),
        prop::array::uniform3(-1.0f64..1.0).prop_filter("axis", |a| {
            (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt() > 0.1
        }),
    )
        .prop_map(|(kind, xyz, rpy, axis)| J {
            kind,
            xyz,
            rpy,
            axis,
        })
}

fn urdf(joints: &[J]) -> String {
    let mut s = String::from("<robot name=\"random\">\n<link name=\"l0\"/>\n");
    for (i, j) in joints.iter().enumerate() {
        let f = |v: [f64; 3]| format!("{:?} {:?} {:?}", v[0], v[1], v[2]);
        let limit = match j.kind {
            "revolute" => "<limit lower=\"-3\" upper=\"3\" velocity=\"2\"/>",
            "prismatic" => "<limit lower=\"-0.5\" upper=\"0.5\" velocity=\"1\"/>",
            _ => "",
        };
        s += &format!(
            "<link name=\"l{}\"/>\n<joint name=\"j{i}\" type=\"{}\"><parent link=\"l{i}\"/><child link=\"l{}\"/><origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/>{limit}</joint>\n",
            i + 1,
            j.kind,
            i + 1,
            f(j.xyz),
            f(j.rpy),
            f(j.axis)
        );
    }
    s + "</robot>\n"
}

/// The product of the joints' transforms, each `origin * motion(q)`.
fn product(joints: &[J], q: &[f64]) -> Isometry3<f64> {
    let mut t = Isometry3::identity();
    let mut k = 0;
    for j in joints {
        let origin = Isometry3::from_parts(
            Translation3::new(j.xyz[0], j.xyz[1], j.xyz[2]),
            UnitQuaternion::from_euler_angles(j.rpy[0], j.rpy[1], j.rpy[2]),
        );
        let axis = Unit::new_normalize(Vector3::new(j.axis[0], j.axis[1], j.axis[2]));
        let motion = match j.kind {
            "fixed" => Isometry3::identity(),
            "prismatic" => Isometry3::translation(axis.x * q[k], axis.y * q[k], axis.z * q[k]),
            _ => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&axis, q[k]),
            ),
        };
        if j.kind != "fixed" {
            k += 1;
        }
        t = t * origin * motion;
    }
    t
}

fn chain() -> impl Strategy<Value = (Vec<J>, Vec<f64>)> {
    prop::collection::vec(joint(), 1..9)
        .prop_filter("a movable joint", |js| js.iter().any(|j| j.kind != "fixed"))
        .prop_flat_map(|js| {
            let n = js.iter().filter(|j| j.kind != "fixed").count();
            (Just(js), prop::collection::vec(-0.45f64..0.45, n))
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn fk_is_the_product_of_the_joint_transforms((joints, q) in chain()) {
        let arm = Arm::from_urdf_str(&urdf(&joints), "random.urdf", None, None).unwrap();
        prop_assert_eq!(arm.dof(), q.len());
        let want = robots::Pose::from_iso(&product(&joints, &q));
        let got = arm.fk(&q).unwrap();
        prop_assert!(got.position_distance(&want) < 1e-12, "{:?} vs {:?}", got, want);
        prop_assert!(got.orientation_distance(&want) < 1e-12);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    // Six or seven revolute joints with random axes and offsets, a seed
    // 0.2 rad from q in every joint.
    #[test]
    fn ik_of_fk_has_the_same_fk(
        joints in prop::collection::vec(joint().prop_map(|j| J { kind: "revolute", ..j }), 6..8),
        q in prop::collection::vec(-2.0f64..2.0, 7),
        signs in prop::collection::vec(prop::bool::ANY, 7),
    ) {
        let arm = Arm::from_urdf_str(&urdf(&joints), "random.urdf", None, None).unwrap();
        let q = &q[..arm.dof()];
        let target = arm.fk(q).unwrap();
        let seed: Vec<f64> = q.iter().zip(&signs).map(|(v, s)| if *s { v + 0.2 } else { v - 0.2 }).collect();
        let sol = arm.ik(&target, &seed, &IkConfig::default()).unwrap();
        let got = arm.fk(&sol).unwrap();
        prop_assert!(arm.within_limits(&sol));
        prop_assert!(got.position_distance(&target) < 1e-8);
        prop_assert!(got.orientation_distance(&target) < 1e-8);
    }
}
