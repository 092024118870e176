//! Systems on a bare world, no GPU: transform propagation and the figure swap system.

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
fn a_deep_chain_spawned_children_first_composes_every_link() {
    // 200 links, each a unit up and a turn of 1° about Z, spawned from the tip down (the child
    // before its parent, so a visit in spawn order meets each entity before its parent).
    let mut world = World::new();
    let step = Transform {
        translation: Vec3::Y,
        rotation: glam::Quat::from_rotation_z(1f32.to_radians()),
        ..Transform::IDENTITY
    };
    let links: Vec<hecs::Entity> = (0..200).map(|_| world.spawn((step,))).collect();
    for pair in links.windows(2) {
        world.insert_one(pair[0], Parent(pair[1])).unwrap();
    }
    for _ in 0..2 {
        propagate_transforms(&mut world);
        let mut expected = glam::Mat4::IDENTITY;
        for (depth, &link) in links.iter().rev().enumerate() {
            expected *= step.matrix();
            assert!(global(&world, link).abs_diff_eq(expected, 1e-3), "link {depth}");
        }
    }
    // Moving the root moves the tip on the next run.
    world.get::<&mut Transform>(links[199]).unwrap().translation = Vec3::new(5.0, 1.0, 0.0);
    propagate_transforms(&mut world);
    let tip = global(&world, links[0]).transform_point3(Vec3::ZERO);
    let mut expected = glam::Mat4::IDENTITY;
    for (i, _) in links.iter().enumerate() {
        let local = if i == 0 { Transform { translation: Vec3::new(5.0, 1.0, 0.0), ..step } } else { step };
        expected *= local.matrix();
    }
    assert!(tip.abs_diff_eq(expected.transform_point3(Vec3::ZERO), 1e-3), "{tip}");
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

// ---- the figure swap system, on a bare world: prefabs without GPU resources ----

use engine::{FigureSource, Figures, Name, Prefab, PrefabNode, Selection, SwapOutcome, swap_figure};

/// A prefab of `nodes` named entities (a root node and children), `bytes` large, bounds given.
fn prefab(name: &str, nodes: usize, bytes: u64, bounds: (Vec3, Vec3)) -> Prefab {
    let nodes = (0..nodes)
        .map(|i| PrefabNode {
            name: Some(format!("{name}/{i}")),
            ..PrefabNode::empty(if i == 0 { None } else { Some(0) }, Transform::from_translation(Vec3::X * i as f32))
        })
        .collect();
    Prefab { name: name.into(), nodes, gpu_bytes: bytes, bounds: Some(bounds), ..Prefab::default() }
}

fn five_figures(budget: u64) -> Figures {
    Figures::new((0..5).map(|i| FigureSource::File(format!("figure{i}.glb").into())).collect(), budget)
}

/// Names of every entity in the world.
fn names(world: &World) -> Vec<String> {
    let mut names: Vec<String> = world.query::<&Name>().iter().map(|n| n.0.clone()).collect();
    names.sort();
    names
}

#[test]
fn selecting_each_figure_leaves_exactly_its_entities() {
    let mut world = World::new();
    world.spawn((Name("camera".into()), Transform::IDENTITY));
    world.spawn((Name("sun".into()), Transform::IDENTITY));
    let mut figures = five_figures(u64::MAX);
    let unit = (Vec3::splat(-1.0), Vec3::ONE);
    for i in 0..5 {
        figures.insert(i, prefab(&format!("f{i}"), 2 + i, 100, unit));
    }
    for round in 0..2 {
        for i in (0..5).rev() {
            let outcome = swap_figure(&mut world, &mut figures, Selection(i));
            assert!(
                matches!(outcome, SwapOutcome::Swapped { to, .. } if to == i),
                "round {round} figure {i}: {outcome:?}"
            );
            let mut expected: Vec<String> = (0..2 + i).map(|n| format!("f{i}/{n}")).collect();
            expected.extend(["camera".into(), "sun".into(), format!("f{i}")]);
            expected.sort();
            assert_eq!(names(&world), expected, "figure {i}");
            assert_eq!(world.len() as usize, 2 + 1 + 2 + i, "figure {i}: entities without names left behind");
            assert_eq!(figures.shown().map(|(s, _)| s), Some(i));
        }
    }
    // Selecting the figure on show changes nothing; a selection past the list is refused.
    assert_eq!(swap_figure(&mut world, &mut figures, Selection(0)), SwapOutcome::Unchanged);
    assert_eq!(swap_figure(&mut world, &mut figures, Selection(9)), SwapOutcome::Invalid(9));
    assert_eq!(figures.shown().map(|(s, _)| s), Some(0));
}

#[test]
fn a_figure_not_loaded_yet_leaves_the_old_one_on_show() {
    let mut world = World::new();
    let mut figures = five_figures(u64::MAX);
    figures.insert(0, prefab("f0", 3, 100, (Vec3::ZERO, Vec3::ONE)));
    swap_figure(&mut world, &mut figures, Selection(0));
    let before = names(&world);
    assert_eq!(swap_figure(&mut world, &mut figures, Selection(3)), SwapOutcome::Missing(3));
    assert_eq!(names(&world), before);
    // Once it has arrived, the next run swaps.
    figures.insert(3, prefab("f3", 1, 100, (Vec3::ZERO, Vec3::ONE)));
    assert_eq!(swap_figure(&mut world, &mut figures, Selection(3)), SwapOutcome::Swapped { from: Some(0), to: 3 });
    assert_eq!(names(&world), ["f3", "f3/0"]);
}

#[test]
fn the_cache_stays_within_its_budget_over_100_swaps_and_evicts_the_least_recently_shown() {
    let mut world = World::new();
    // Room for two figures besides the one on show.
    let mut figures = five_figures(2 * 300);
    let (mut loads, mut freed) = (0, 0);
    let mut seed = 12345u32;
    for _ in 0..100 {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        let i = (seed >> 16) as usize % 5;
        if let SwapOutcome::Missing(m) = swap_figure(&mut world, &mut figures, Selection(i)) {
            // What Figures::update does: load it, then swap again.
            figures.insert(m, prefab(&format!("f{m}"), 4, 300, (Vec3::ZERO, Vec3::ONE)));
            loads += 1;
            assert!(matches!(swap_figure(&mut world, &mut figures, Selection(i)), SwapOutcome::Swapped { .. }));
        }
        freed += figures.take_evicted().len();
        let (count, bytes) = figures.cached();
        assert!(count <= 3 && bytes <= 900, "{count} figures, {bytes} bytes cached");
        assert_eq!(world.len(), 5, "one figure's root and four nodes");
    }
    assert_eq!(loads - freed, figures.cached().0, "every load is cached or was evicted");
    assert!(loads > 5, "the budget made figures load again ({loads} loads)");

    // Least recently shown goes first: show 0, 1, 2, 3 in turn and 0 is the one evicted.
    let mut figures = five_figures(2 * 300);
    for i in 0..4 {
        figures.insert(i, prefab(&format!("f{i}"), 1, 300, (Vec3::ZERO, Vec3::ONE)));
        swap_figure(&mut world, &mut figures, Selection(i));
    }
    let evicted: Vec<String> = figures.take_evicted().into_iter().map(|p| p.name).collect();
    assert_eq!(evicted, ["f0"]);
    assert!(figures.prefab(0).is_none() && (1..4).all(|i| figures.prefab(i).is_some()));
}

#[test]
fn figures_are_scaled_into_the_unit_sphere() {
    let mut world = World::new();
    let mut figures = five_figures(u64::MAX);
    // A figure 40 units across, far from the origin, and one a hundredth of a unit.
    let cases = [(Vec3::new(10.0, 20.0, 30.0), Vec3::new(30.0, 40.0, 50.0)), (Vec3::splat(-0.005), Vec3::splat(0.005))];
    for (i, (lo, hi)) in cases.into_iter().enumerate() {
        let mut p = prefab("box", 0, 1, (lo, hi));
        p.nodes = vec![
            PrefabNode::empty(None, Transform::from_translation(lo)),
            PrefabNode::empty(None, Transform::from_translation(hi)),
        ];
        figures.insert(i, p);
        swap_figure(&mut world, &mut figures, Selection(i));
        propagate_transforms(&mut world);
        let (_, spawned) = figures.shown().unwrap();
        let corners: Vec<Vec3> =
            spawned.entities.iter().map(|&e| global(&world, e).transform_point3(Vec3::ZERO)).collect();
        // Opposite corners of the bounds land on opposite points of the unit sphere.
        assert!((corners[0] + corners[1]).length() < 1e-4, "{corners:?}");
        assert!((corners[0].length() - 1.0).abs() < 1e-4 && (corners[1].length() - 1.0).abs() < 1e-4, "{corners:?}");
    }
}
