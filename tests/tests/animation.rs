//! Animation, skins and morph targets end to end: generated files (built like the glTF
//! tutorial's SimpleSkin and SimpleMorph, and the built-in tentacle) load with every field; the
//! vertices the GPU's deform pass writes equal the CPU's posing within 1e-4 at several times;
//! the raster and the reference draw the same pose (mean FLIP within the fidelity bound);
//! culling and picking see the pose; and bad animation or skin data is a warning or a one-line
//! error, never a panic.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};

use engine::animation::{Interpolation, Property, Target};
use engine::assets::gltf::{ModelData, parse_gltf_bytes};
use engine::assets::samples;
use engine::compare::{CompareImage, compare};
use engine::reference::{Environment, Reference, ReferenceOptions};
use engine::systems::{Prefab, posed_mesh_data};
use engine::{AnimationPlayer, Camera, Deform, Light, Mesh, OrbitCamera, Renderer, Transform};
use glam::{Quat, Vec3};
use serde_json::{Value, json};
use tests::gpu;

fn parse(name: &str, bytes: Vec<u8>) -> Result<ModelData, engine::GltfError> {
    parse_gltf_bytes(Path::new(name), bytes, None)
}

#[test]
fn the_simple_skin_reads_its_joints_matrices_influences_and_clip() {
    let data = parse("skin.gltf", samples::simple_skin(false)).unwrap();
    assert_eq!(data.skins.len(), 1);
    let skin = &data.skins[0];
    assert_eq!(skin.joints.len(), 2);
    // Joints are indices into the model's nodes: the root and its child, by name.
    let names: Vec<_> = skin.joints.iter().map(|&j| data.nodes[j].name.clone().unwrap()).collect();
    assert_eq!(names, ["root", "child"]);
    assert_eq!(skin.inverse_bind[1], glam::Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)));
    let strip = data.nodes.iter().find(|n| n.name.as_deref() == Some("strip")).unwrap();
    assert_eq!(strip.skin, Some(0));
    let deformation = data.primitives[0].deformation.as_ref().expect("skin influences");
    let influences = deformation.skin.as_ref().unwrap();
    assert_eq!((influences.sets, influences.joint_count), (1, 2));
    // The top row follows the child alone, the middle row both equally.
    let vertex = |v: usize| &influences.weights[v * 4..v * 4 + 4];
    assert_eq!(vertex(9), [0.0, 1.0, 0.0, 0.0]);
    assert_eq!(vertex(4), [0.5, 0.5, 0.0, 0.0]);
    assert_eq!(data.animations.len(), 1);
    let clip = &data.animations[0];
    assert_eq!((clip.name.as_deref(), clip.duration), (Some("bend"), 4.0));
    assert_eq!(clip.channels[0].property, Property::Rotation);
    assert_eq!(clip.channels[0].target, Target::Node(skin.joints[1]));
    assert_eq!(clip.samplers[0].interpolation, Interpolation::Linear);

    let two = parse("skin2.gltf", samples::simple_skin(true)).unwrap();
    let influences = two.primitives[0].deformation.as_ref().unwrap().skin.as_ref().unwrap();
    assert_eq!(influences.sets, 2, "JOINTS_1 and WEIGHTS_1 are read");
    assert_eq!(&influences.weights[4 * 8..4 * 8 + 8], [0.5, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0]);
}

#[test]
fn the_simple_morph_reads_its_targets_weights_and_clip() {
    let data = parse("morph.gltf", samples::simple_morph()).unwrap();
    let primitive = &data.primitives[0];
    let deformation = primitive.deformation.as_ref().expect("morph targets");
    assert_eq!(deformation.targets.len(), 2);
    assert_eq!(deformation.targets[0].positions[2], [0.0, 1.0, 0.0]);
    assert_eq!(deformation.targets[0].normals[2], [0.0, 0.5, 0.0]);
    assert!(deformation.targets[1].normals.is_empty(), "the second target has no normal deltas");
    assert_eq!(deformation.targets[1].positions[0], [-0.5, 0.0, 0.0]);
    assert_eq!(primitive.weights, [0.5, 0.25], "the mesh's default weights");
    let clip = &data.animations[0];
    assert_eq!((clip.channels[0].property, clip.samplers[0].width), (Property::Weights, 2));
}

#[test]
fn the_tentacle_reads_both_clips_and_its_pointer_channel() {
    let data = parse("tentacle.gltf", samples::tentacle()).unwrap();
    let names: Vec<_> = data.animations.iter().map(|c| c.name.clone().unwrap()).collect();
    assert_eq!(names, ["sway", "curl", "glow"]);
    let sway = &data.animations[0];
    let glow = &data.animations[2];
    assert!(glow.channels.iter().any(|c| c.target == Target::Material(0) && c.property == Property::Emissive));
    assert!(sway.channels.iter().any(|c| c.property == Property::Weights));
    assert!(sway.samplers.iter().any(|s| s.interpolation == Interpolation::CubicSpline));
    assert_eq!(data.skins[0].joints.len(), samples::TENTACLE_JOINTS);
}

/// A change to a file's JSON.
type Edit = Box<dyn Fn(&mut Value)>;

/// A file's JSON, changed by `edit`, written back with its data-URI buffer.
fn edited(bytes: Vec<u8>, edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let mut document: Value = serde_json::from_slice(&bytes).unwrap();
    edit(&mut document);
    serde_json::to_vec(&document).unwrap()
}

#[test]
fn bad_animation_data_drops_the_clip_and_bad_skins_are_one_line_errors() {
    // Animation problems: the model loads, without the clip.
    let cases: [(&str, Edit); 4] = [
        ("out-of-range sampler", Box::new(|d| d["animations"][0]["channels"][0]["sampler"] = json!(7))),
        ("input not increasing", Box::new(|d| d["animations"][0]["samplers"][0]["input"] = json!(4))),
        ("output count mismatch", Box::new(|d| d["animations"][0]["samplers"][0]["output"] = json!(0))),
        ("unknown interpolation", Box::new(|d| d["animations"][0]["samplers"][0]["interpolation"] = json!("SMOOTH"))),
    ];
    for (what, edit) in cases {
        let data =
            parse("bad.gltf", edited(samples::simple_skin(false), edit)).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(data.animations.is_empty(), "{what}: the clip is dropped");
        assert_eq!(data.skins.len(), 1, "{what}: the rest loads");
    }
    // Skin problems: one-line errors naming the place.
    let cases: [(&str, Edit, &str); 3] = [
        (
            "joint not in the scene",
            Box::new(|d| {
                d["nodes"].as_array_mut().unwrap().push(json!({ "name": "elsewhere" }));
                d["skins"][0]["joints"] = json!([1, 3]);
            }),
            "skins[0].joints[1]",
        ),
        ("matrix count", Box::new(|d| d["skins"][0]["inverseBindMatrices"] = json!(4)), "inverseBindMatrices"),
        ("skin that does not exist", Box::new(|d| d["nodes"][0]["skin"] = json!(5)), "skin 5 does not exist"),
    ];
    for (what, edit, expected) in cases {
        let error = parse("bad.gltf", edited(samples::simple_skin(false), edit)).expect_err(what).to_string();
        assert!(error.contains(expected), "{what}: {error}");
        assert!(!error.contains('\n'), "{what}: one line: {error}");
    }
    // Morph deltas of the wrong length.
    let error = parse(
        "bad.gltf",
        edited(samples::simple_morph(), |d| d["meshes"][0]["primitives"][0]["targets"][1]["POSITION"] = json!(9)),
    )
    .expect_err("a target of the wrong length");
    assert!(error.to_string().contains("targets[1].POSITION"), "{error}");
}

fn renderer(size: u32) -> Option<Renderer> {
    let mut renderer = Renderer::new(gpu()?, size, size).unwrap();
    renderer.settings.background = engine::Background::Color([0.2; 3]);
    Some(renderer)
}

fn spawn(renderer: &mut Renderer, world: &mut hecs::World, name: &str, bytes: Vec<u8>) -> (Prefab, hecs::Entity) {
    let data = parse(name, bytes).unwrap();
    let prefab = engine::systems::model::build_prefab(renderer, data, Vec::new(), 0.0).unwrap();
    let spawned = prefab.spawn(world, Transform::IDENTITY);
    (prefab, spawned.root)
}

fn set_time(world: &mut hecs::World, root: hecs::Entity, clip: usize, time: f32) {
    let mut player = world.get::<&mut AnimationPlayer>(root).unwrap();
    player.clip = clip;
    player.time = time;
}

/// Every deformed entity's GPU vertices against the CPU's posing of the same pose.
fn gpu_matches_cpu(name: &str, bytes: Vec<u8>, clip: usize, times: &[f32]) {
    let Some(mut renderer) = renderer(32) else { return };
    let mut world = hecs::World::new();
    let (_prefab, root) = spawn(&mut renderer, &mut world, name, bytes);
    world.spawn((Camera::default(), Transform::from_translation(Vec3::new(0.0, 1.0, 6.0))));
    let mut moved = 0.0f32;
    let mut first: Option<Vec<engine::Vertex>> = None;
    for &t in times {
        set_time(&mut world, root, clip, t);
        engine::render_image(&mut world, &mut renderer).unwrap();
        let deformed: Vec<(hecs::Entity, Mesh)> =
            world.query::<(hecs::Entity, &Deform, &Mesh)>().iter().map(|(e, _, m)| (e, *m)).collect();
        assert!(!deformed.is_empty(), "{name}: deformed entities");
        for (entity, mesh) in deformed {
            assert_eq!(renderer.posed_mesh(entity), Some(mesh.0), "{name}: the entity draws its posed copy");
            let gpu_vertices = renderer.read_vertices(mesh.0).unwrap();
            let cpu = posed_mesh_data(&world, &renderer, entity).unwrap();
            assert_eq!(gpu_vertices.len(), cpu.vertices.len());
            for (i, (g, c)) in gpu_vertices.iter().zip(&cpu.vertices).enumerate() {
                let fields = [
                    (&g.position[..], &c.position[..], "position"),
                    (&g.normal[..], &c.normal[..], "normal"),
                    (&g.tangent[..], &c.tangent[..], "tangent"),
                    (&g.uv0[..], &c.uv0[..], "uv"),
                ];
                for (a, b, field) in fields {
                    let error = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max);
                    assert!(error <= 1e-4, "{name} at {t} s: vertex {i}'s {field}: GPU {a:?}, CPU {b:?}");
                }
            }
            match &first {
                None => first = Some(cpu.vertices.clone()),
                Some(f) => {
                    for (a, b) in f.iter().zip(&cpu.vertices) {
                        moved = moved.max(Vec3::from(a.position).distance(Vec3::from(b.position)));
                    }
                }
            }
        }
    }
    assert!(moved > 0.05, "{name}: the pose changes over time (moved {moved})");
}

#[test]
fn the_gpu_skins_the_simple_skin_as_the_cpu_does() {
    gpu_matches_cpu("skin.gltf", samples::simple_skin(false), 0, &[0.0, 0.5, 1.7, 2.0, 3.2]);
}

#[test]
fn the_gpu_skins_two_influence_sets_as_the_cpu_does() {
    gpu_matches_cpu("skin2.gltf", samples::simple_skin(true), 0, &[0.0, 1.3, 2.0]);
}

#[test]
fn the_gpu_morphs_the_simple_morph_as_the_cpu_does() {
    gpu_matches_cpu("morph.gltf", samples::simple_morph(), 0, &[0.0, 0.4, 1.0, 1.5]);
}

#[test]
fn the_gpu_poses_the_tentacle_as_the_cpu_does() {
    gpu_matches_cpu("tentacle.gltf", samples::tentacle(), 0, &[0.0, 0.6, 1.3]);
    gpu_matches_cpu("tentacle.gltf", samples::tentacle(), 1, &[0.4, 1.5]);
}

#[test]
fn the_skinned_strip_bends_to_hand_computed_positions() {
    // At 2 s the child joint is turned 90° about Z: the top corners, which follow it alone, end
    // up a unit left of the joint (at (0, 1)): (0, 1, 0) + Rz(90°)·(x, 1, 0) for x = 0, 1.
    let Some(mut renderer) = renderer(32) else { return };
    let mut world = hecs::World::new();
    let (_prefab, root) = spawn(&mut renderer, &mut world, "skin.gltf", samples::simple_skin(false));
    set_time(&mut world, root, 0, 2.0);
    engine::systems::update_scene(&mut world, &mut renderer).unwrap();
    let (entity, mesh) =
        world.query::<(hecs::Entity, &Deform, &Mesh)>().iter().map(|(e, _, m)| (e, *m)).next().unwrap();
    let _ = entity;
    let vertices = renderer.read_vertices(mesh.0).unwrap();
    let expected = [Vec3::new(-1.0, 1.0, 0.0), Vec3::new(-1.0, 2.0, 0.0)];
    for (v, e) in vertices[8..10].iter().zip(expected) {
        assert!(Vec3::from(v.position).distance(e) < 1e-5, "{:?} vs {e}", v.position);
    }
    // The bottom row follows the root alone: unmoved.
    assert!(Vec3::from(vertices[1].position).distance(Vec3::X) < 1e-6);
    // Its normal is still +Z (a rotation about Z keeps it).
    assert!(Vec3::from(vertices[9].normal).distance(Vec3::Z) < 1e-5);
}

#[test]
fn culling_and_picking_see_the_pose_not_the_bind_pose() {
    let Some(mut renderer) = renderer(64) else { return };
    let mut world = hecs::World::new();
    let (_prefab, root) = spawn(&mut renderer, &mut world, "skin.gltf", samples::simple_skin(false));
    // A camera looking at (-1.5, 1.5): empty in the bind pose (the strip spans x in [0, 1]),
    // where the top rows swing at 2 s.
    let target = Vec3::new(-1.2, 1.6, 0.0);
    let eye = target + Vec3::new(0.0, 0.0, 2.0);
    world.spawn((
        Camera { fov_y: 20f32.to_radians(), ..Camera::default() },
        Transform::looking_at(eye, target, Vec3::Y),
    ));
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::NEG_Z)));
    set_time(&mut world, root, 0, 0.0);
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().drawn, 0, "the bind pose is out of view");
    assert!(engine::pick(&world, &renderer, eye, target - eye).is_none(), "nothing there in the bind pose");
    set_time(&mut world, root, 0, 2.0);
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().drawn, 1, "the posed strip is in view");
    let ray_target = Vec3::new(-0.5, 1.5, 0.0);
    let hit = engine::pick(&world, &renderer, Vec3::new(-0.5, 1.5, 2.0), ray_target - Vec3::new(-0.5, 1.5, 2.0));
    let hit = hit.expect("picking hits the posed triangles");
    assert!(hit.point.distance(ray_target) < 1e-4, "{:?}", hit.point);
    assert!(world.get::<&Deform>(hit.entity).is_ok());
}

#[test]
fn animation_pointers_drive_material_factors() {
    let Some(mut renderer) = renderer(32) else { return };
    let mut world = hecs::World::new();
    let (_prefab, root) = spawn(&mut renderer, &mut world, "tentacle.gltf", samples::tentacle());
    let emissive_at = |world: &mut hecs::World, renderer: &mut Renderer, t: f32| {
        set_time(world, root, 2, t);
        engine::systems::update_scene(world, renderer).unwrap();
        let mut query = world.query::<(&Deform, &engine::PbrMaterial)>();
        query.iter().next().unwrap().1.emissive
    };
    assert_eq!(emissive_at(&mut world, &mut renderer, 0.0), [0.0; 3]);
    let mid = emissive_at(&mut world, &mut renderer, 1.0);
    assert!((mid[0] - 0.6).abs() < 1e-6 && (mid[1] - 0.25).abs() < 1e-6, "{mid:?}");
    let quarter = emissive_at(&mut world, &mut renderer, 0.5);
    assert!((quarter[0] - 0.3).abs() < 1e-6, "linear between the keys: {quarter:?}");
}

#[test]
fn changing_clips_puts_the_rest_pose_back_first() {
    let Some(mut renderer) = renderer(32) else { return };
    let mut world = hecs::World::new();
    let (_prefab, root) = spawn(&mut renderer, &mut world, "tentacle.gltf", samples::tentacle());
    set_time(&mut world, root, 0, 0.7);
    engine::systems::update_scene(&mut world, &mut renderer).unwrap();
    let weights = |world: &hecs::World| {
        let mut q = world.query::<&engine::MorphWeights>();
        q.iter().next().unwrap().0.clone()
    };
    assert!(weights(&world)[0] > 0.1, "sway pulses the bulge");
    set_time(&mut world, root, 1, 0.7);
    engine::systems::update_scene(&mut world, &mut renderer).unwrap();
    assert_eq!(weights(&world), [0.0], "curl does not animate the bulge: back to the mesh's weight");
    let player = world.get::<&AnimationPlayer>(root).unwrap();
    let joint = player.targets.nodes[player.clips[1].channels[0].target_node().unwrap()];
    drop(player);
    let rotation = world.get::<&Transform>(joint).unwrap().rotation;
    let expected =
        engine::animation::slerp(Quat::IDENTITY, Quat::from_rotation_z(std::f32::consts::PI / 9.0), 0.7 / 1.5);
    assert!(rotation.angle_between(expected) < 1e-4);
}

#[test]
fn the_reference_draws_the_same_pose_as_the_raster() {
    const SIZE: u32 = 96;
    let Some(mut renderer) = renderer(SIZE) else { return };
    renderer.settings.shadows.enabled = false;
    let source = engine::EnvironmentSource::Uniform([0.3; 3]);
    renderer.load_environment(&source, &tests::samples::small_bake_settings(), None).unwrap();
    let mut world = hecs::World::new();
    let (_prefab, root) = spawn(&mut renderer, &mut world, "tentacle.gltf", samples::tentacle());
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-1.0, -1.0, -1.0))));
    let orbit = OrbitCamera { theta: 20.0, phi: 80.0, radius: 3.6, target: Vec3::new(0.0, 1.0, 0.0) };
    world.spawn((Camera::default(), orbit.transform()));
    set_time(&mut world, root, 0, 0.8);
    let raster = engine::render_image(&mut world, &mut renderer).unwrap();
    let environment = Environment::load(&source).unwrap();
    let scene = engine::systems::reference_scene(&mut world, &renderer, &environment, SIZE, SIZE);
    let mut reference = Reference::new(Arc::new(scene), ReferenceOptions::unoccluded(), 1).unwrap();
    assert!(reference.add_samples(16, &AtomicBool::new(false), &AtomicU64::new(0)));
    let truth = reference.image().to_rendered(&renderer.settings);
    let result = compare(&CompareImage::from_rendered(&truth), &CompareImage::from_rendered(&raster)).unwrap();
    // The bind pose drawn by one side and the pose by the other would differ far more.
    let covered = (0..SIZE * SIZE).filter(|i| truth.hdr_pixel(i % SIZE, i / SIZE) != raster.hdr_pixel(0, 0)).count();
    assert!(covered > 300, "the tentacle covers the frame ({covered} pixels)");
    let dir = tests::scratch_dir("animation");
    raster.save_png(&dir.join("tentacle-raster.png")).unwrap();
    truth.save_png(&dir.join("tentacle-reference.png")).unwrap();
    assert!(result.mean_flip <= 0.05, "mean FLIP {} (images in {})", result.mean_flip, dir.display());
}

/// Every deformed entity's GPU vertices against the CPU's, within 1e-4.
fn check_every_copy(world: &hecs::World, renderer: &mut Renderer) -> usize {
    let deformed: Vec<(hecs::Entity, Mesh)> =
        world.query::<(hecs::Entity, &Deform, &Mesh)>().iter().map(|(e, _, m)| (e, *m)).collect();
    for &(entity, mesh) in &deformed {
        let gpu_vertices = renderer.read_vertices(mesh.0).unwrap();
        let cpu = posed_mesh_data(world, renderer, entity).unwrap();
        for (g, c) in gpu_vertices.iter().zip(&cpu.vertices) {
            assert!(Vec3::from(g.position).distance(Vec3::from(c.position)) < 1e-4, "{entity:?}");
        }
    }
    deformed.len()
}

#[test]
fn copies_of_one_mesh_share_pages_that_grow_and_reuse_freed_copies() {
    let Some(mut renderer) = renderer(48) else { return };
    let mut world = hecs::World::new();
    let data = parse("tentacle.gltf", samples::tentacle()).unwrap();
    let prefab = engine::systems::model::build_prefab(&mut renderer, data, Vec::new(), 0.0).unwrap();
    world.spawn((Camera::default(), Transform::from_translation(Vec3::new(0.0, 1.0, 12.0))));
    let spawn = |world: &mut hecs::World, i: usize| {
        let spawned = prefab.spawn(world, Transform::from_translation(Vec3::new(i as f32 - 3.0, 0.0, 0.0)));
        set_time(world, spawned.root, 0, i as f32 * 0.21);
        spawned
    };
    // Six copies: more than a page's first buffers hold, so they grow and the first copies move.
    let spawned: Vec<_> = (0..6).map(|i| spawn(&mut world, i)).collect();
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(check_every_copy(&world, &mut renderer), 6);
    assert_eq!(renderer.stats().posed_meshes, 6);
    // Two go, three come: the freed copies are reused, and every copy still poses right.
    spawned[1].despawn(&mut world);
    spawned[4].despawn(&mut world);
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().posed_meshes, 4);
    for i in 6..9 {
        spawn(&mut world, i);
    }
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(check_every_copy(&world, &mut renderer), 7);
    assert_eq!(renderer.stats().posed_meshes, 7);
    // A paused figure writes no pose.
    let writes = renderer.stats().pose_writes;
    engine::render_image(&mut world, &mut renderer).unwrap();
    assert_eq!(renderer.stats().pose_writes, writes, "nothing moved: no pose written");
}

#[test]
fn the_modes_and_the_probe_see_the_posed_mesh() {
    use engine::ShadingMode::{Direct, Emissive, Full, Indirect};
    const SIZE: u32 = 64;
    let Some(mut renderer) = renderer(SIZE) else { return };
    renderer.settings.background = engine::Background::Transparent;
    let source = engine::EnvironmentSource::Uniform([0.3; 3]);
    renderer.load_environment(&source, &tests::samples::small_bake_settings(), None).unwrap();
    let mut world = hecs::World::new();
    let (_prefab, root) = spawn(&mut renderer, &mut world, "tentacle.gltf", samples::tentacle());
    world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-1.0, -1.0, -1.0))));
    let orbit = OrbitCamera { theta: 0.0, phi: 90.0, radius: 3.2, target: Vec3::new(0.0, 1.0, 0.0) };
    world.spawn((Camera::default(), orbit.transform()));
    for (_, material) in world.query_mut::<(&Deform, &mut engine::PbrMaterial)>() {
        material.emissive = [0.2, 0.05, 0.0];
    }
    let image = |world: &mut hecs::World, renderer: &mut Renderer, mode, time| {
        renderer.settings.mode = mode;
        set_time(world, root, 1, time);
        engine::render_image(world, renderer).unwrap()
    };
    // The curl at its height bends the tip sideways: pixels covered then and not in the rest pose.
    let rest = image(&mut world, &mut renderer, Full, 0.0);
    let [full, direct, indirect, emissive] =
        [Full, Direct, Indirect, Emissive].map(|m| image(&mut world, &mut renderer, m, 1.5));
    let covered = |i: &engine::RenderedImage, x, y| i.hdr_pixel(x, y)[3] > 0.999;
    let mut sums = 0;
    let mut moved = None;
    for y in 0..SIZE {
        for x in 0..SIZE {
            if !covered(&full, x, y) {
                continue;
            }
            if !covered(&rest, x, y) {
                moved = moved.or(Some((x, y)));
            }
            for c in 0..3 {
                let parts = direct.hdr_pixel(x, y)[c] + indirect.hdr_pixel(x, y)[c] + emissive.hdr_pixel(x, y)[c];
                let whole = full.hdr_pixel(x, y)[c];
                assert!((parts - whole).abs() <= 0.005 * whole.max(0.02), "({x},{y}): {parts} vs {whole}");
            }
            sums += 1;
        }
    }
    assert!(sums > 200, "the sums hold at {sums} covered pixels");
    let (x, y) = moved.expect("the curl covers pixels the rest pose does not");
    renderer.settings.mode = Full;
    let probe = engine::probe_pixel(&mut world, &mut renderer, x, y).unwrap();
    let (value, frame) = (probe.value(Full), full.hdr_pixel(x, y));
    assert!(
        (0..3).all(|c| (value[c] - frame[c]).abs() <= 0.02 * frame[c].max(0.02)),
        "probe {value:?} vs frame {frame:?}"
    );
}
