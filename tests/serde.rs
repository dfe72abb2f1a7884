//! The `serde` feature: parameters, lights and BRDFs round-trip through
//! JSON, and deserializing runs the constructors' validation, so that an
//! invalid file is an error carrying the crate's own message.

#![cfg(feature = "serde")]

use serde::de::value::{Error as ValueError, MapDeserializer};
use serde::Deserialize;
use shading::{
    BlinnPhong, BlinnPhongBrdf, BlinnPhongNormalization, Brdf, ColoredLight, EnergyPolicy, Lambert,
    LambertBrdf, Light, ModifiedPhongBrdf, Phong, ShadingModel, SurfaceColor, Terms, Vec3,
};

fn round_trip<T>(value: &T) -> T
where
    T: serde::Serialize + for<'de> Deserialize<'de> + PartialEq + core::fmt::Debug,
{
    let json = serde_json::to_string(value).unwrap();
    let back: T = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{json}: {e}"));
    assert_eq!(&back, value, "{json}");
    back
}

/// The error message of reading `json` as a `T`.
fn error<T: for<'de> Deserialize<'de> + core::fmt::Debug>(json: &str) -> String {
    serde_json::from_str::<T>(json).unwrap_err().to_string()
}

#[test]
fn models_round_trip() {
    round_trip(&Lambert::<f32>::new(0.7).unwrap());
    round_trip(&Lambert::<f64>::new(0.7).unwrap().with_ambient(0.5).unwrap());
    round_trip(&Phong::<f32>::new(0.6, 0.3, 32.0).unwrap());
    round_trip(
        &Phong::<f64>::new(0.6, 0.3, 0.0)
            .unwrap()
            .with_ambient(2.0)
            .unwrap(),
    );
    round_trip(&BlinnPhong::<f32>::new(0.6, 0.3, 128.0).unwrap());
    round_trip(&BlinnPhong::<f64>::new(0.1, 0.9, 1e4).unwrap());
}

#[test]
fn the_format_is_the_constructors_parameters() {
    let phong: Phong = Phong::new(0.5, 0.25, 32.0).unwrap();
    assert_eq!(
        serde_json::to_string(&phong).unwrap(),
        r#"{"k_d":0.5,"k_s":0.25,"shininess":32.0,"k_a":1.0}"#
    );
    let light = Light::with_powers(Vec3::Z, 0.5, 2.0).unwrap();
    assert_eq!(
        serde_json::to_string(&light).unwrap(),
        r#"{"direction":[0.0,0.0,1.0],"diffuse":0.5,"specular":2.0}"#
    );
    let brdf = BlinnPhongBrdf::new(0.25f32, 0.5, 8.0, BlinnPhongNormalization::Popular).unwrap();
    assert_eq!(
        serde_json::to_string(&brdf).unwrap(),
        r#"{"k_d":0.25,"k_s":0.5,"exponent":8.0,"normalization":"popular"}"#
    );
}

#[test]
fn omitted_fields_take_the_constructors_defaults() {
    let phong: Phong = serde_json::from_str(r#"{"k_d":0.6,"k_s":0.3,"shininess":8}"#).unwrap();
    assert_eq!(phong, Phong::new(0.6, 0.3, 8.0).unwrap());
    assert_eq!(phong.ambient_coefficient(), 1.0);
    let light: Light = serde_json::from_str(r#"{"direction":[0,0.6,0.8]}"#).unwrap();
    assert_eq!(light, Light::new(Vec3::new(0.0, 0.6, 0.8)));
    let brdf: BlinnPhongBrdf<f64> =
        serde_json::from_str(r#"{"k_d":0.2,"k_s":0.8,"exponent":20}"#).unwrap();
    assert_eq!(brdf.normalization(), BlinnPhongNormalization::Exact);
}

#[test]
fn invalid_parameters_are_errors_with_the_crates_message() {
    let e = error::<Phong>(r#"{"k_d":0.6,"k_s":-1,"shininess":8}"#);
    assert!(
        e.contains("invalid parameter `k_s` = -1: must be finite and ≥ 0"),
        "{e}"
    );
    let e = error::<BlinnPhong<f64>>(r#"{"k_d":-0.5,"k_s":1,"shininess":8}"#);
    assert!(e.contains("invalid parameter `k_d` = -0.5"), "{e}");
    let e = error::<Lambert>(r#"{"k_d":0.5,"k_a":-2}"#);
    assert!(e.contains("invalid parameter `k_a` = -2"), "{e}");
    let e = error::<Light>(r#"{"direction":[0,0,1],"specular":-3}"#);
    assert!(e.contains("invalid parameter `specular` = -3"), "{e}");
}

#[test]
fn a_nan_shininess_is_an_error_with_the_crates_message() {
    // JSON has no NaN, so go through serde's own value deserializer.
    let fields = vec![("k_d", 0.5f32), ("k_s", 0.5), ("shininess", f32::NAN)];
    let e = Phong::<f32>::deserialize(MapDeserializer::<_, ValueError>::new(fields.into_iter()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("invalid parameter `shininess` = NaN: must be finite and ≥ 0"),
        "{e}"
    );
    let fields = vec![("k_d", 0.5f64), ("k_s", f64::INFINITY), ("exponent", 2.0)];
    let e = ModifiedPhongBrdf::<f64>::deserialize(MapDeserializer::<_, ValueError>::new(
        fields.into_iter(),
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("invalid parameter `k_s` = inf"), "{e}");
}

#[test]
fn malformed_files_are_errors() {
    let e = error::<Phong>(r#"{"k_d":0.6,"k_s":0.3}"#);
    assert!(e.contains("missing field `shininess`"), "{e}");
    let e = error::<Phong>(r#"{"k_d":0.6,"k_s":0.3,"shininess":8,"alpha":8}"#);
    assert!(e.contains("unknown field `alpha`"), "{e}");
    let e = error::<Lambert>(r#"{"k_d":"bright"}"#);
    assert!(e.contains("invalid type"), "{e}");
}

#[test]
fn light_directions_must_be_unit() {
    let e = error::<Light>(r#"{"direction":[0,0,2]}"#);
    assert!(
        e.contains("invalid parameter `direction` = 2: must be a unit vector"),
        "{e}"
    );
    let e = error::<Light<f64>>(r#"{"direction":[0,0,0]}"#);
    assert!(e.contains("`direction` = 0"), "{e}");
    // Within the models' tolerance (| |L|² − 1 | ≤ 1e-3): accepted as given.
    let light: Light = serde_json::from_str(r#"{"direction":[0,0,1.0004]}"#).unwrap();
    assert_eq!(light.direction(), Vec3::new(0.0, 0.0, 1.0004));
}

#[test]
fn lights_and_colours_round_trip() {
    round_trip(&Light::<f32>::new(Vec3::new(0.0, 0.6, 0.8)));
    round_trip(&Light::<f64>::with_powers(shading::DVec3::X, 0.25, 4.0).unwrap());
    let colored = ColoredLight {
        light: Light::<f32>::new(Vec3::Z),
        color: Vec3::new(1.0, 0.5, 0.25),
    };
    round_trip(&colored);
    let json = serde_json::to_string(&colored).unwrap();
    assert_eq!(
        json,
        r#"{"light":{"direction":[0.0,0.0,1.0],"diffuse":1.0,"specular":1.0},"color":[1.0,0.5,0.25]}"#
    );
    // The nested light is validated too.
    let e = error::<ColoredLight>(r#"{"light":{"direction":[1,1,1]},"color":[1,1,1]}"#);
    assert!(e.contains("`direction`"), "{e}");
    round_trip(&SurfaceColor::plastic(Vec3::new(0.8, 0.1, 0.1)));
    round_trip(&SurfaceColor::metal(shading::DVec3::new(0.9, 0.6, 0.2)));
    round_trip(&Terms {
        ambient: 0.1f32,
        diffuse: 0.5,
        specular: 0.25,
    });
}

#[test]
fn brdfs_round_trip() {
    round_trip(&LambertBrdf::<f32>::new(0.8).unwrap());
    round_trip(&ModifiedPhongBrdf::<f64>::new(0.3, 0.6, 50.0).unwrap());
    for normalization in [
        BlinnPhongNormalization::Exact,
        BlinnPhongNormalization::Popular,
    ] {
        round_trip(&BlinnPhongBrdf::<f32>::new(0.2, 0.7, 8.8, normalization).unwrap());
    }
    // Rescaled coefficients are written as they are, and read back as valid.
    let rescaled =
        ModifiedPhongBrdf::with_policy(0.5f32, 1.5, 50.0, EnergyPolicy::Rescale).unwrap();
    round_trip(&rescaled);
    let rescaled = BlinnPhongBrdf::with_policy(
        0.3f32,
        0.7,
        8.8,
        BlinnPhongNormalization::Popular,
        EnergyPolicy::Rescale,
    )
    .unwrap();
    let back = round_trip(&rescaled);
    assert!(back.albedo_bound() <= 1.0);
}

#[test]
fn energy_gain_is_rejected_unless_the_file_allows_it() {
    let e = error::<ModifiedPhongBrdf>(r#"{"k_d":0.5,"k_s":0.6,"exponent":10}"#);
    assert!(e.contains("gain energy"), "{e}");
    let e = error::<LambertBrdf<f64>>(r#"{"k_d":1.5}"#);
    assert!(e.contains("gain energy"), "{e}");

    let allowed: ModifiedPhongBrdf =
        serde_json::from_str(r#"{"k_d":0.5,"k_s":0.6,"exponent":10,"energy_policy":"allow"}"#)
            .unwrap();
    assert_eq!((allowed.k_d(), allowed.k_s()), (0.5, 0.6));
    // A BRDF that gains energy is written with its policy, so it reads back.
    let json = serde_json::to_string(&allowed).unwrap();
    assert_eq!(
        json,
        r#"{"k_d":0.5,"k_s":0.6,"exponent":10.0,"energy_policy":"allow"}"#
    );
    round_trip(&allowed);

    let rescaled: ModifiedPhongBrdf<f64> =
        serde_json::from_str(r#"{"k_d":0.5,"k_s":1.5,"exponent":10,"energy_policy":"rescale"}"#)
            .unwrap();
    assert!(rescaled.k_d() + rescaled.k_s() <= 1.0);
    assert!((rescaled.k_s() / rescaled.k_d() - 3.0).abs() < 1e-12);

    let e = error::<BlinnPhongBrdf>(
        r#"{"k_d":0.2,"k_s":0.8,"exponent":8.8,"normalization":"popular"}"#,
    );
    assert!(e.contains("gain energy"), "{e}");
    let e = error::<BlinnPhongBrdf>(
        r#"{"k_d":0.2,"k_s":0.8,"exponent":8.8,"normalization":"approximate"}"#,
    );
    assert!(e.contains("unknown variant `approximate`"), "{e}");
}

#[test]
fn the_policy_enums_use_snake_case() {
    assert_eq!(
        serde_json::to_string(&EnergyPolicy::Rescale).unwrap(),
        r#""rescale""#
    );
    assert_eq!(
        serde_json::from_str::<BlinnPhongNormalization>(r#""popular""#).unwrap(),
        BlinnPhongNormalization::Popular
    );
}
