//! Systems on a bare world, no GPU: transform propagation.

use engine::systems::propagate_transforms;
use engine::{GlobalTransform, Parent, Transform};
use glam::{Quat, Vec3};
use hecs::World;

fn global(world: &World, e: hecs::Entity) -> glam::Mat4 {
    world.get::<&GlobalTransform>(e).expect("global transform").0
}

#[test]
fn roots_get_their_local_matrix() {
    let mut world = World::new();
    let t = Transform {
        translation: Vec3::new(1.0, 2.0, 3.0),
        rotation: Quat::from_rotation_y(0.5),
        scale: Vec3::splat(2.0),
    };
    let e = world.spawn((t,));
    propagate_transforms(&mut world);
    assert!(global(&world, e).abs_diff_eq(t.matrix(), 1e-6));
}

#[test]
fn children_compose_with_parent_translation_rotation_and_scale() {
    let mut world = World::new();
    let parent = world.spawn((Transform {
        translation: Vec3::new(10.0, 0.0, 0.0),
        rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        scale: Vec3::splat(2.0),
    },));
    let child = world.spawn((Transform::from_translation(Vec3::new(1.0, 0.0, 0.0)), Parent(parent)));
    let grandchild = world.spawn((
        Transform { scale: Vec3::new(1.0, 3.0, 1.0), ..Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)) },
        Parent(child),
    ));
    propagate_transforms(&mut world);
    // Child origin: parent scales (1,0,0) to (2,0,0), rotates it 90° about Z to (0,2,0), then translates.
    let child_origin = global(&world, child).transform_point3(Vec3::ZERO);
    assert!(child_origin.abs_diff_eq(Vec3::new(10.0, 2.0, 0.0), 1e-5), "{child_origin}");
    // Grandchild origin: (0,1,0) in the child's frame is scaled by 2 and rotated: (-2,0,0) from the child.
    let g = global(&world, grandchild);
    assert!(g.transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(8.0, 2.0, 0.0), 1e-5));
    // Scales multiply: a unit Y vector in the grandchild is 3 (own) x 2 (parent) long.
    assert!((g.transform_vector3(Vec3::Y).length() - 6.0).abs() < 1e-5);
}

#[test]
fn moving_a_parent_moves_its_children_on_the_next_run() {
    let mut world = World::new();
    let parent = world.spawn((Transform::IDENTITY,));
    let child = world.spawn((Transform::from_translation(Vec3::X), Parent(parent)));
    propagate_transforms(&mut world);
    world.get::<&mut Transform>(parent).unwrap().translation = Vec3::new(0.0, 5.0, 0.0);
    propagate_transforms(&mut world);
    assert!(global(&world, child).transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(1.0, 5.0, 0.0), 1e-6));
}

#[test]
fn despawned_parent_leaves_a_root_and_cycles_terminate() {
    let mut world = World::new();
    let parent = world.spawn((Transform::from_translation(Vec3::Y),));
    let orphan = world.spawn((Transform::from_translation(Vec3::X), Parent(parent)));
    world.despawn(parent).unwrap();
    propagate_transforms(&mut world);
    assert!(global(&world, orphan).transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::X, 1e-6));

    // a -> b -> a: both still get a finite world matrix, and the call returns.
    let a = world.spawn((Transform::from_translation(Vec3::X),));
    let b = world.spawn((Transform::from_translation(Vec3::Y), Parent(a)));
    world.insert_one(a, Parent(b)).unwrap();
    propagate_transforms(&mut world);
    for e in [a, b] {
        assert!(global(&world, e).is_finite());
    }
}

#[test]
fn orbit_camera_follows_the_render_fidelity_convention() {
    // theta 0, phi 90: on +Z looking towards -Z.
    let c = engine::OrbitCamera { theta: 0.0, phi: 90.0, radius: 3.0, target: Vec3::ZERO };
    assert!(c.eye().abs_diff_eq(Vec3::new(0.0, 0.0, 3.0), 1e-5));
    let t = c.transform();
    assert!((t.rotation * Vec3::NEG_Z).abs_diff_eq(Vec3::NEG_Z, 1e-5));
    // theta 90 puts the camera on +X; phi 0 on +Y (the pole still gives a valid rotation).
    let c = engine::OrbitCamera { theta: 90.0, ..c };
    assert!(c.eye().abs_diff_eq(Vec3::new(3.0, 0.0, 0.0), 1e-5));
    let top = engine::OrbitCamera { phi: 0.0, ..c };
    assert!(top.eye().abs_diff_eq(Vec3::new(0.0, 3.0, 0.0), 1e-5));
    assert!((top.transform().rotation * Vec3::NEG_Z).abs_diff_eq(Vec3::NEG_Y, 1e-5));
}

#[test]
fn uv_sphere_is_closed_outward_and_counter_clockwise() {
    let mesh = engine::uv_sphere(1.0, 32, 16);
    assert!(mesh.indices.iter().all(|&i| (i as usize) < mesh.vertices.len()));
    let mut signed_volume = 0.0f64;
    for tri in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| Vec3::from(mesh.vertices[i as usize].position).as_dvec3());
        // Counter-clockwise seen from outside: the face normal points away from the centre.
        let n = (b - a).cross(c - a);
        assert!(n.dot(a + b + c) > 0.0, "inward-facing triangle {tri:?}");
        signed_volume += a.dot(b.cross(c)) / 6.0;
    }
    // The polyhedron's volume approaches 4/3 pi from below.
    assert!(signed_volume > 0.95 * 4.0 / 3.0 * std::f64::consts::PI && signed_volume < 4.19, "{signed_volume}");
    for v in &mesh.vertices {
        let (p, n, t) = (Vec3::from(v.position), Vec3::from(v.normal), Vec3::from_slice(&v.tangent[..3]));
        assert!(p.abs_diff_eq(n, 1e-5) && (n.length() - 1.0).abs() < 1e-5);
        assert!(t.dot(n).abs() < 1e-5 && (t.length() - 1.0).abs() < 1e-5);
    }
}

#[test]
fn mip_chains_box_filter_in_the_right_colour_space() {
    use engine::TextureData;
    // Linear data averages as stored: (0 + 255 + 255 + 0) / 4 rounds to 128.
    let linear = TextureData::new(2, 2, [[0u8, 0, 0, 0], [255; 4], [255; 4], [0; 4]].concat(), false);
    let mips = linear.mip_chain();
    assert_eq!(mips.len(), 1);
    assert_eq!((mips[0].width, mips[0].height), (1, 1));
    assert_eq!(mips[0].rgba8, vec![128, 128, 128, 128]);
    // sRGB colour averages in linear light: half of white is sRGB 188, alpha stays linear.
    let srgb = TextureData { srgb: true, ..linear.clone() };
    assert_eq!(srgb.mip_chain()[0].rgba8, vec![188, 188, 188, 128]);
    // Full chains down to 1x1, odd sizes clamping their last column.
    let odd = TextureData::new(3, 1, [[30u8, 0, 0, 255], [90, 0, 0, 255], [200, 0, 0, 255]].concat(), false);
    let chain = odd.mip_chain();
    assert_eq!(chain.len(), 1);
    assert_eq!(chain[0].rgba8[0], 60, "(30 + 90) / 2 from the first two columns");
    let big = TextureData::new(2048, 1024, vec![77; 2048 * 1024 * 4], true);
    let chain = big.mip_chain();
    assert_eq!(chain.len() as u32 + 1, big.full_mip_count());
    assert_eq!((chain.last().unwrap().width, chain.last().unwrap().height), (1, 1));
    assert!(chain.iter().all(|l| l.rgba8.iter().all(|&v| v.abs_diff(77) <= 1)), "a flat image stays flat");
}

#[test]
fn mip_levels_match_a_float_box_filter_to_one_step() {
    use engine::TextureData;
    // sRGB transfer functions (IEC 61966-2-1), written here apart from the engine's tables.
    let decode = |v: u8| {
        let c = v as f64 / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    };
    let encode = |l: f64| {
        let c = if l <= 0.0031308 { l * 12.92 } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
        (c * 255.0).round()
    };
    // A 37x22 image of pseudo-random bytes (odd and even sizes on the way down).
    let (w, h) = (37usize, 22usize);
    let mut state = 0x2545f491u32;
    let bytes: Vec<u8> = (0..w * h * 4)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            (state >> 24) as u8
        })
        .collect();
    for srgb in [false, true] {
        let texture = TextureData::new(w as u32, h as u32, bytes.clone(), srgb);
        let chain = texture.mip_chain();
        let level = &chain[0];
        assert_eq!((level.width, level.height), (18, 11));
        let mut worst = 0.0f64;
        for y in 0..11 {
            for x in 0..18 {
                for c in 0..4 {
                    let texel = |dx: usize, dy: usize| bytes[((2 * y + dy) * w + 2 * x + dx) * 4 + c];
                    let block = [texel(0, 0), texel(1, 0), texel(0, 1), texel(1, 1)];
                    let expected = if srgb && c < 3 {
                        encode(block.iter().map(|&v| decode(v)).sum::<f64>() / 4.0)
                    } else {
                        block.iter().map(|&v| v as f64).sum::<f64>() / 4.0
                    };
                    let got = level.rgba8[(y * 18 + x) * 4 + c] as f64;
                    worst = worst.max((got - expected).abs());
                }
            }
        }
        assert!(worst <= 1.0, "srgb {srgb}: a texel is {worst} 8-bit steps from the float box filter");
    }
}

#[test]
fn uv_transform_matches_the_khr_texture_transform_matrix() {
    // KHR_texture_transform: matrix = translation * rotation * scale, built from GLSL-style columns.
    let t = engine::UvTransform { offset: [0.25, -0.5], rotation: std::f32::consts::FRAC_PI_8, scale: [1.5, 0.75] };
    let (c, s) = (t.rotation.cos(), t.rotation.sin());
    let translation = glam::Mat3::from_cols_array(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, t.offset[0], t.offset[1], 1.0]);
    let rotation = glam::Mat3::from_cols_array(&[c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0]);
    let scale = glam::Mat3::from_cols_array(&[t.scale[0], 0.0, 0.0, 0.0, t.scale[1], 0.0, 0.0, 0.0, 1.0]);
    let m = translation * rotation * scale;
    let rows = t.rows();
    for uv in [glam::Vec2::new(0.0, 0.0), glam::Vec2::new(1.0, 0.0), glam::Vec2::new(0.3, 0.8)] {
        let expected = (m * uv.extend(1.0)).truncate();
        let actual = glam::Vec2::new(
            rows[0][0] * uv.x + rows[0][1] * uv.y + rows[0][2],
            rows[1][0] * uv.x + rows[1][1] * uv.y + rows[1][2],
        );
        assert!(actual.abs_diff_eq(expected, 1e-6), "{uv}: {actual} vs {expected}");
    }
    let identity = engine::UvTransform::default().rows();
    assert_eq!(identity, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
}
