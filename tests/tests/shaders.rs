//! Shader tests on the CPU: every WGSL module parses and validates with naga, every file in
//! `shaders/` is part of a module, and each GPU mirror struct has the size naga computes for the
//! WGSL struct of the same name.

use std::collections::BTreeSet;
use std::path::Path;

use engine::gpu::layout::GpuStruct;
use engine::gpu::shaders;
use engine::ibl::params::{FaceParams, IrradianceParams, LutParams, PrefilterParams, ToCubeParams};
use engine::render::uniforms::*;

fn validate(source: &engine::gpu::shaders::ShaderModuleSource) -> (naga::Module, naga::valid::ModuleInfo) {
    validate_text(source, source.source())
}

fn validate_text(
    source: &engine::gpu::shaders::ShaderModuleSource,
    text: String,
) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(&text)
        .unwrap_or_else(|e| panic!("{} does not parse:\n{}", source.name, e.emit_to_string(&text)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{} does not validate:\n{}", source.name, e.emit_to_string(&text)));
    (module, info)
}

#[test]
fn every_shader_module_validates() {
    for source in shaders::ALL {
        let (module, _) = validate(source);
        let entry_points: Vec<&str> = module.entry_points.iter().map(|e| e.name.as_str()).collect();
        let compute = module.entry_points.iter().all(|e| e.stage == naga::ShaderStage::Compute);
        let render = entry_points.contains(&"vs_main") && entry_points.contains(&"fs_main");
        assert!(render || (compute && !entry_points.is_empty()), "{}: {entry_points:?}", source.name);
    }
    // The entry points the environment bake's pipelines name.
    for (source, entry) in [
        (&shaders::IBL_TO_CUBE, "main"),
        (&shaders::IBL_BRIGHT, "histogram"),
        (&shaders::IBL_BRIGHT, "threshold"),
        (&shaders::IBL_BRIGHT, "extract"),
        (&shaders::IBL_DOWNSAMPLE, "main"),
        (&shaders::IBL_DOWNSAMPLE, "copy_faces"),
        (&shaders::IBL_PREFILTER, "main"),
        (&shaders::IBL_PREFILTER, "upsample"),
        (&shaders::IBL_IRRADIANCE, "main"),
        (&shaders::IBL_IRRADIANCE, "project_sh"),
        (&shaders::IBL_BRDF_LUT, "main"),
    ] {
        let (module, _) = validate(source);
        assert!(module.entry_points.iter().any(|e| e.name == entry), "{} has no {entry}", source.name);
    }
}

#[test]
fn every_wgsl_file_is_used() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders");
    let mut on_disk = BTreeSet::new();
    let mut stack = vec![root.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "wgsl") {
                on_disk.insert(path.strip_prefix(&root).unwrap().to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let used: BTreeSet<String> = shaders::ALL.iter().flat_map(|m| m.files.iter().map(|f| f.path.to_string())).collect();
    assert_eq!(on_disk, used, "files in shaders/ vs files the engine composes");
}

/// The layout naga computes for the WGSL struct `name` in `module`: each member's name and
/// offset, and the struct's size.
fn wgsl_layout(module: &naga::Module, name: &str) -> Result<(Vec<(String, usize)>, usize), String> {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (handle, ty) =
        module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).ok_or(format!("no WGSL struct {name}"))?;
    let naga::TypeInner::Struct { members, .. } = &ty.inner else { return Err(format!("{name} is not a struct")) };
    let fields = members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize)).collect();
    Ok((fields, layouter[handle].size as usize))
}

/// Whether `T`'s fields have the names and offsets of the WGSL struct's members (padding, named
/// `_*` on both sides, is compared only through the offsets around it) and the same size.
fn mirror_mismatch<T: GpuStruct>(module: &naga::Module) -> Result<(), String> {
    let (members, size) = wgsl_layout(module, T::WGSL_NAME)?;
    let named = |name: &str| !name.starts_with('_');
    let wgsl: Vec<(String, usize)> = members.into_iter().filter(|(n, _)| named(n)).collect();
    let rust: Vec<(String, usize)> =
        T::FIELDS.iter().filter(|f| named(f.name)).map(|f| (f.name.to_string(), f.offset)).collect();
    if rust != wgsl {
        return Err(format!("{}: Rust (field, offset) {rust:?}\nvs WGSL {wgsl:?}", T::WGSL_NAME));
    }
    if size != size_of::<T>() {
        return Err(format!("{}: WGSL size {size} vs Rust size {}", T::WGSL_NAME, size_of::<T>()));
    }
    Ok(())
}

fn check_mirror<T: GpuStruct>(module: &naga::Module) {
    if let Err(e) = mirror_mismatch::<T>(module) {
        panic!("{e}");
    }
}

#[test]
fn rust_mirror_structs_match_wgsl_layouts() {
    let (pbr, _) = validate(&shaders::PBR);
    let (tonemap, _) = validate(&shaders::TONEMAP_MULTISAMPLED);
    let (gather, _) = validate(&shaders::INSTANCES);
    check_mirror::<ShadingSwitches>(&pbr);
    check_mirror::<FrameUniforms>(&pbr);
    check_mirror::<GpuLight>(&pbr);
    check_mirror::<LightsUniform>(&pbr);
    check_mirror::<ShadowView>(&pbr);
    check_mirror::<ShadowUniforms>(&pbr);
    let (shadow, _) = validate(&shaders::SHADOW);
    check_mirror::<CasterView>(&shadow);
    check_mirror::<MaterialUniforms>(&shadow);
    check_mirror::<EnvironmentUniforms>(&pbr);
    check_mirror::<EnvironmentUniforms>(&tonemap);
    check_mirror::<FrameUniforms>(&tonemap);
    check_mirror::<UvTransformRows>(&pbr);
    check_mirror::<MaterialUniforms>(&pbr);
    check_mirror::<TonemapUniforms>(&tonemap);
    check_mirror::<InstanceData>(&gather);
    check_mirror::<GatherParams>(&gather);
    let (deform, _) = validate(&shaders::DEFORM);
    check_mirror::<DeformParams>(&deform);
    let (to_cube, _) = validate(&shaders::IBL_TO_CUBE);
    let (bright, _) = validate(&shaders::IBL_BRIGHT);
    let (downsample, _) = validate(&shaders::IBL_DOWNSAMPLE);
    let (prefilter, _) = validate(&shaders::IBL_PREFILTER);
    let (irradiance, _) = validate(&shaders::IBL_IRRADIANCE);
    let (lut, _) = validate(&shaders::IBL_BRDF_LUT);
    check_mirror::<ToCubeParams>(&to_cube);
    check_mirror::<FaceParams>(&bright);
    check_mirror::<FaceParams>(&downsample);
    check_mirror::<PrefilterParams>(&prefilter);
    check_mirror::<IrradianceParams>(&irradiance);
    check_mirror::<LutParams>(&lut);
    // Each bake shader binds its own parameters as `params` at group 0, binding 0.
    for (module, ty) in [
        (&to_cube, "ToCubeParams"),
        (&bright, "FaceParams"),
        (&downsample, "FaceParams"),
        (&prefilter, "PrefilterParams"),
        (&irradiance, "IrradianceParams"),
        (&lut, "LutParams"),
    ] {
        let (_, var) = module.global_variables.iter().find(|(_, v)| v.name.as_deref() == Some("params")).unwrap();
        assert_eq!(var.binding, Some(naga::ResourceBinding { group: 0, binding: 0 }));
        assert_eq!(module.types[var.ty].name.as_deref(), Some(ty));
    }
    assert_eq!(MAX_LIGHTS * size_of::<GpuLight>() + 16, size_of::<LightsUniform>());
}

engine::gpu_struct! {
    /// `ShadingSwitches` with two fields swapped: what the layout check must catch.
    pub struct ShadingSwitchesMoved {
        /// Moved.
        pub mode: u32,
        /// Moved.
        pub visibility: u32,
        /// In place.
        pub diffuse: u32,
        /// In place.
        pub multiscatter: u32,
    }
}

engine::gpu_struct! {
    /// `TonemapUniforms` with its padding left out: every later field moves.
    pub struct TonemapUniformsUnpadded {
        /// In place.
        pub exposure: f32,
        /// In place.
        pub curve: u32,
        /// Moved up by the missing padding.
        pub display: u32,
        /// Moved.
        pub curve_b: u32,
        /// Moved.
        pub display_b: u32,
        /// Moved.
        pub split: f32,
        /// Padding.
        pub _pad0: [u32; 2],
    }
}

#[test]
fn the_layout_check_catches_a_moved_field() {
    let (pbr, _) = validate(&shaders::PBR);
    let (tonemap, _) = validate(&shaders::TONEMAP_MULTISAMPLED);
    // Under the WGSL names, so the check compares them with the real structs.
    let renamed = |module: &naga::Module, from: &str, to: &str| {
        let mut module = module.clone();
        let handle = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(from)).unwrap().0;
        let mut ty = module.types[handle].clone();
        ty.name = Some(to.to_string());
        module.types.replace(handle, ty);
        module
    };
    let pbr = renamed(&pbr, "ShadingSwitches", "ShadingSwitchesMoved");
    let tonemap = renamed(&tonemap, "TonemapUniforms", "TonemapUniformsUnpadded");
    let moved = mirror_mismatch::<ShadingSwitchesMoved>(&pbr).unwrap_err();
    assert!(moved.contains("vs WGSL"), "{moved}");
    let unpadded = mirror_mismatch::<TonemapUniformsUnpadded>(&tonemap).unwrap_err();
    assert!(unpadded.contains("vs WGSL"), "{unpadded}");
}

/// The `@group(group)` bindings of `module`: the name and binding of each variable.
fn wgsl_bindings(module: &naga::Module, group: u32) -> BTreeSet<(String, u32)> {
    module
        .global_variables
        .iter()
        .filter_map(|(_, v)| {
            let b = v.binding.as_ref()?;
            (b.group == group).then(|| (v.name.clone().unwrap_or_default(), b.binding))
        })
        .collect()
}

#[test]
fn binding_constants_match_the_wgsl_bindings() {
    use engine::render::bindings;
    let named =
        |all: &[(&str, u32)]| -> BTreeSet<(String, u32)> { all.iter().map(|(n, b)| (n.to_string(), *b)).collect() };
    let (pbr, _) = validate(&shaders::PBR);
    assert_eq!(wgsl_bindings(&pbr, bindings::FRAME), named(&bindings::frame::ALL), "pbr.wgsl, group 0");
    assert_eq!(wgsl_bindings(&pbr, bindings::ENVIRONMENT), named(&bindings::environment::ALL), "pbr.wgsl, group 1");
    let material: BTreeSet<(String, u32)> = bindings::material::all().into_iter().collect();
    assert_eq!(wgsl_bindings(&pbr, bindings::MATERIAL), material, "pbr.wgsl, group 2");
    assert_eq!(wgsl_bindings(&pbr, bindings::SCENE_COPY), named(&bindings::scene_copy::ALL), "pbr.wgsl, group 3");
    let (opaque, _) = validate_text(&shaders::PBR, shaders::PBR.source_for(bindings::SLOT_BITS));
    assert!(wgsl_bindings(&opaque, bindings::SCENE_COPY).is_empty(), "only the transmissive variants bind group 3");
    for source in [&shaders::TONEMAP_MULTISAMPLED, &shaders::TONEMAP_SINGLE] {
        let (tonemap, _) = validate(source);
        assert_eq!(wgsl_bindings(&tonemap, bindings::FRAME), named(&bindings::frame::ALL), "{}", source.name);
        assert_eq!(
            wgsl_bindings(&tonemap, bindings::ENVIRONMENT),
            named(&bindings::environment::ALL),
            "{}",
            source.name
        );
        assert_eq!(wgsl_bindings(&tonemap, bindings::TONEMAP_INPUT), named(&bindings::tonemap::ALL), "{}", source.name);
    }
    let (gather, _) = validate(&shaders::INSTANCES);
    assert_eq!(wgsl_bindings(&gather, 0), named(&bindings::gather::ALL), "instances.wgsl");
    let (deform, _) = validate(&shaders::DEFORM);
    assert_eq!(wgsl_bindings(&deform, 0), named(&bindings::deform::ALL), "deform.wgsl");
    // The bake shaders, each its own group 0.
    use engine::ibl::params::bindings as bake;
    for (source, all) in [
        (&shaders::IBL_TO_CUBE, &bake::to_cube::ALL[..]),
        (&shaders::IBL_BRIGHT, &bake::bright::ALL[..]),
        (&shaders::IBL_DOWNSAMPLE, &bake::downsample::ALL[..]),
        (&shaders::IBL_PREFILTER, &bake::prefilter::ALL[..]),
        (&shaders::IBL_IRRADIANCE, &bake::irradiance::ALL[..]),
        (&shaders::IBL_BRDF_LUT, &bake::lut::ALL[..]),
    ] {
        let (module, _) = validate(source);
        assert_eq!(wgsl_bindings(&module, 0), named(all), "{}", source.name);
    }
    assert_eq!(bindings::MATERIAL_TEXTURE_SLOTS as usize * 2 + 1, material.len());
}

/// A variant's module declares the material textures of the slots it samples and no others, so
/// its pipeline layout binds only those (`SceneLayouts::material`), and it validates for any set.
#[test]
fn each_variant_declares_only_the_texture_slots_it_samples() {
    use engine::render::bindings::{self, material};
    let sets = [0, 1, 0b11111, 1 << 10, 0b101_0101_0101, bindings::SLOT_BITS];
    for slots in sets {
        for source in [&shaders::PBR, &shaders::SHADOW] {
            let (module, _) = validate_text(source, source.source_for(slots));
            let expected: BTreeSet<(String, u32)> = material::all()
                .into_iter()
                .filter(|(_, b)| *b == material::MATERIAL || slots & (1 << ((b - 1) / 2)) != 0)
                .collect();
            let declared = wgsl_bindings(&module, bindings::MATERIAL);
            // The shadow module reads no more than it declares; the PBR module declares exactly the set.
            if source.name == shaders::PBR.name {
                assert_eq!(declared, expected, "{} for slots {slots:015b}", source.name);
            } else {
                assert!(declared.is_subset(&expected), "{} for slots {slots:015b}: {declared:?}", source.name);
            }
        }
    }
}

/// Past a device's per-stage limits, a material's extension slots are left out, the highest
/// first, and the core five last; within them nothing is dropped.
#[test]
fn a_material_over_the_stage_budget_keeps_its_core_slots() {
    use engine::render::bindings::{SLOT_BITS, fit_slot_budget, material_slot_budget};
    let downlevel = wgpu::Limits::downlevel_defaults();
    assert_eq!(
        material_slot_budget(&downlevel, false),
        10,
        "16 textures and 16 samplers a stage, less the scene's 6 and 3"
    );
    let budget = material_slot_budget(&downlevel, true);
    assert_eq!(budget, 6, "less the scene copy's 4 textures and 1 sampler as well");
    // Of the nineteen slots, the six lowest stay: the core five and the first extension's.
    assert_eq!(fit_slot_budget(SLOT_BITS, budget), (0x3f, SLOT_BITS & !0x3f));
    assert_eq!(fit_slot_budget(SLOT_BITS, 19), (SLOT_BITS, 0));
    assert_eq!(fit_slot_budget(SLOT_BITS, 8), (0xff, SLOT_BITS & !0xff));
    assert_eq!(fit_slot_budget(0b100_0010_0001, 2), (0b10_0001, 0b100_0000_0000));
    assert_eq!(fit_slot_budget(0b11111, 0), (0, 0b11111));
    // Bits past the slots (occlusion read from metallic-roughness) are not slots.
    assert_eq!(fit_slot_budget(1 << 19 | 1, 1), (1, 0));
}

/// The textures and samplers the PBR module binds outside the material group, counted in the
/// WGSL of an opaque and of a transmissive variant: what the slot budget leaves room for.
#[test]
fn the_slot_budget_counts_what_the_scene_binds() {
    use engine::render::bindings::{
        self, SCENE_COPY_SAMPLERS, SCENE_COPY_TEXTURES, SCENE_STAGE_SAMPLERS, SCENE_STAGE_TEXTURES,
    };
    let count = |module: &naga::Module| {
        let (mut textures, mut samplers) = (0, 0);
        for (_, v) in module.global_variables.iter() {
            if v.binding.as_ref().is_none_or(|b| b.group == bindings::MATERIAL) {
                continue;
            }
            match module.types[v.ty].inner {
                naga::TypeInner::Image { .. } => textures += 1,
                naga::TypeInner::Sampler { .. } => samplers += 1,
                _ => {}
            }
        }
        (textures, samplers)
    };
    let (opaque, _) = validate_text(&shaders::PBR, shaders::PBR.source_for(bindings::SLOT_BITS));
    assert_eq!(count(&opaque), (SCENE_STAGE_TEXTURES, SCENE_STAGE_SAMPLERS), "an opaque variant");
    let (transmissive, _) = validate(&shaders::PBR);
    let expected = (SCENE_STAGE_TEXTURES + SCENE_COPY_TEXTURES, SCENE_STAGE_SAMPLERS + SCENE_COPY_SAMPLERS);
    assert_eq!(count(&transmissive), expected, "a transmissive variant");
}

/// Every `override` of `module` by name.
fn overrides(module: &naga::Module) -> BTreeSet<String> {
    module.overrides.iter().filter_map(|(_, o)| o.name.clone()).collect()
}

#[test]
fn pipeline_constants_name_the_shaders_overrides() {
    let (pbr, _) = validate(&shaders::PBR);
    use engine::render::passes::pbr::{FrameVariant, LightSet, PbrPass, PipelineKey};
    let key = PipelineKey {
        blend: false,
        double_sided: false,
        mirrored: false,
        masked: false,
        unlit: false,
        textures: 0,
        uv1: 0,
        uv_transformed: 0,
        clearcoat: false,
        anisotropy: false,
        iridescence: false,
        sheen: false,
        transmission: false,
        diffuse_transmission: false,
    };
    let frame = FrameVariant::new(&engine::RenderSettings::default(), true, LightSet::default(), None, false);
    let set: BTreeSet<String> =
        PbrPass::pipeline_constants(key, frame).iter().map(|(name, _)| name.to_string()).collect();
    assert_eq!(set, overrides(&pbr), "the PBR pipelines set every override of pbr.wgsl, and no other");
    for source in [&shaders::TONEMAP_MULTISAMPLED, &shaders::TONEMAP_SINGLE] {
        let (tonemap, _) = validate(source);
        let set: BTreeSet<String> =
            engine::render::passes::tonemap::pipeline_constant_names().iter().map(|s| s.to_string()).collect();
        // Its other overrides come with common/bindings.wgsl: the PBR frame variant's, read only
        // by `shading_at`, which the tonemap pass does not call (so their defaults are harmless).
        let rest: BTreeSet<String> = overrides(&tonemap).difference(&set).cloned().collect();
        let shared: BTreeSet<String> = ["VISIBILITY", "MODE", "DIFFUSE", "MULTISCATTER"].map(String::from).into();
        assert!(set.is_subset(&overrides(&tonemap)), "{}: {set:?}", source.name);
        assert_eq!(rest, shared, "{}", source.name);
        let text = source.source();
        let calls = text.lines().filter(|l| l.contains("shading_at(") && !l.trim_start().starts_with("//"));
        assert_eq!(calls.count(), 1, "{}: only bindings.wgsl's definition names shading_at", source.name);
    }
}

/// The value of the WGSL `const` named `name` in `module`, when it is a literal.
fn wgsl_literal(module: &naga::Module, name: &str) -> naga::Literal {
    let (_, constant) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no WGSL const {name}"));
    match module.global_expressions[constant.init] {
        naga::Expression::Literal(literal) => literal,
        ref other => panic!("{name} is not a literal: {other:?}"),
    }
}

#[test]
fn values_mirrored_between_rust_and_wgsl_agree() {
    let (pbr, _) = validate(&shaders::PBR);
    assert_eq!(wgsl_literal(&pbr, "MIN_ROUGHNESS"), naga::Literal::F32(engine::reference::brdf::MIN_ROUGHNESS as f32));
    assert_eq!(wgsl_literal(&pbr, "MAX_LIGHTS"), naga::Literal::U32(MAX_LIGHTS as u32));
    use engine::render::passes::tonemap as t;
    let (tonemap, _) = validate(&shaders::TONEMAP_MULTISAMPLED);
    for (name, value) in [
        ("BACKGROUND_SKY", t::BACKGROUND_SKY),
        ("BACKGROUND_COLOR", t::BACKGROUND_COLOR),
        ("BACKGROUND_TRANSPARENT", t::BACKGROUND_TRANSPARENT),
        ("SKYBOX_PROCEDURAL", t::SKYBOX_PROCEDURAL),
        ("SKYBOX_CUBE", t::SKYBOX_CUBE),
    ] {
        assert_eq!(wgsl_literal(&tonemap, name), naga::Literal::U32(value), "{name}");
    }
    for (i, kind) in t::BackgroundKind::ALL.iter().enumerate() {
        let name = format!("BACKGROUND_KIND_{}", format!("{kind:?}").to_ascii_uppercase());
        assert_eq!(wgsl_literal(&tonemap, &name), naga::Literal::U32(*kind as u32), "{name}");
        assert_eq!(*kind as usize, i);
    }
    use engine::ibl::params as p;
    let (to_cube, _) = validate(&shaders::IBL_TO_CUBE);
    for (name, value) in [
        ("SOURCE_EQUIRECT", p::SOURCE_EQUIRECT),
        ("SOURCE_FACES", p::SOURCE_FACES),
        ("SOURCE_SKY", p::SOURCE_SKY),
        ("SOURCE_UNIFORM", p::SOURCE_UNIFORM),
    ] {
        assert_eq!(wgsl_literal(&to_cube, name), naga::Literal::U32(value), "{name}");
    }
    let (prefilter, _) = validate(&shaders::IBL_PREFILTER);
    assert_eq!(wgsl_literal(&prefilter, "BRIGHT_CAPACITY"), naga::Literal::U32(p::BRIGHT_CAPACITY as u32));
    assert_eq!(wgsl_literal(&prefilter, "HISTOGRAM_BINS"), naga::Literal::U32(p::HISTOGRAM_BINS as u32));
    assert_eq!(wgsl_literal(&prefilter, "BRIGHT_BLOCK"), naga::Literal::U32(p::BRIGHT_BLOCK));
    // The bright-texel stats' histogram array is as long as the bins.
    assert!(shaders::IBL_BRIGHT.source().contains(&format!("histogram: array<atomic<u32>, {}>", p::HISTOGRAM_BINS)));
}

/// Each function of a WGSL file: its name and how many lines it spans (signature to closing brace).
fn function_lengths(source: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    let mut open: Option<(String, usize)> = None;
    for (i, line) in source.lines().enumerate() {
        if open.is_none() && line.starts_with("fn ") {
            let name = line[3..].split('(').next().unwrap_or("").trim().to_string();
            open = Some((name, i));
        }
        if line == "}"
            && let Some((name, start)) = open.take()
        {
            out.push((name, i - start + 1));
        }
    }
    out
}

#[test]
fn no_wgsl_function_is_over_50_lines() {
    let mut functions = 0;
    for module in shaders::ALL {
        for file in module.files {
            for (name, lines) in function_lengths(file.source) {
                functions += 1;
                assert!(lines <= 50, "{}: fn {name} is {lines} lines (at most 50: split it into steps)", file.path);
            }
        }
    }
    assert!(functions > 50, "the scanner found only {functions} functions");
    // The scanner itself: an entry point's attribute line does not hide the function.
    let sample = "@fragment\nfn fs_main() {\n    let a = 1;\n}\nfn b() {\n}\n";
    assert_eq!(function_lengths(sample), vec![("fs_main".to_string(), 3), ("b".to_string(), 2)]);
}

#[test]
fn vertex_layout_matches_the_shader_inputs() {
    let (pbr, _) = validate(&shaders::PBR);
    let vs = pbr.entry_points.iter().find(|e| e.name == "vs_main").unwrap();
    let arguments = &vs.function.arguments;
    assert_eq!(arguments.len(), 2, "vs_main takes a VertexInput and an InstanceInput struct");
    // The instance attributes are InstanceData's columns, in order.
    assert_eq!(INSTANCE_ATTRIBUTES.len() * 16, size_of::<InstanceData>());
    assert_eq!(instance_layout().array_stride as usize, size_of::<InstanceData>());
    assert_eq!(instance_layout().step_mode, wgpu::VertexStepMode::Instance);
    for (i, attribute) in INSTANCE_ATTRIBUTES.iter().enumerate() {
        assert_eq!(attribute.offset as usize, 16 * i);
    }
    for (argument, attributes) in arguments.iter().zip([&VERTEX_ATTRIBUTES[..], &INSTANCE_ATTRIBUTES[..]]) {
        let naga::TypeInner::Struct { members, .. } = &pbr.types[argument.ty].inner else {
            panic!("{:?} is not a struct", argument.name)
        };
        assert_eq!(members.len(), attributes.len());
        for (member, attribute) in members.iter().zip(attributes.iter()) {
            let Some(naga::Binding::Location { location, .. }) = member.binding else {
                panic!("{:?} has no location", member.name)
            };
            assert_eq!(location, attribute.shader_location, "{:?}", member.name);
            let components = match pbr.types[member.ty].inner {
                naga::TypeInner::Vector { size, .. } => size as u64,
                ref other => panic!("unexpected vertex input type {other:?}"),
            };
            assert_eq!(components * 4, attribute.format.size(), "{:?}", member.name);
        }
    }
}

#[test]
fn the_gather_workgroup_is_the_size_its_dispatch_assumes() {
    let (gather, _) = validate(&shaders::INSTANCES);
    let main = gather.entry_points.iter().find(|e| e.name == "main").unwrap();
    assert_eq!(main.workgroup_size, [engine::render::instances::GATHER_GROUP_SIZE, 1, 1]);
    assert_eq!(
        wgsl_u32(shaders::INSTANCES.files[0].source, "GROUP_SIZE"),
        Some(engine::render::instances::GATHER_GROUP_SIZE)
    );
}

/// The value of `const NAME: u32 = Vu;` in `source`.
fn wgsl_u32(source: &str, name: &str) -> Option<u32> {
    let prefix = format!("const {name}: u32 = ");
    let line = source.lines().find_map(|l| l.trim().strip_prefix(prefix.as_str()))?;
    line.trim_end_matches(';').trim_end_matches('u').parse().ok()
}

/// The WGSL constant name a setting's name maps to: `PREFIX_` and the name in upper case.
fn constant(prefix: &str, name: &str) -> String {
    format!("{prefix}_{}", name.to_ascii_uppercase().replace('-', "_"))
}

#[test]
fn every_setting_variant_has_its_wgsl_constant() {
    let pbr = shaders::PBR.source();
    let tonemap = shaders::TONEMAP_MULTISAMPLED.source();
    let mut ids = BTreeSet::new();
    for mode in engine::ShadingMode::ALL {
        let name = constant("MODE", mode.name());
        assert_eq!(wgsl_u32(&pbr, &name), Some(mode.shader_id()), "{name} in pbr.wgsl");
        assert!(pbr.contains(&format!("case {name}:")), "pbr.wgsl has no case for {name}");
        assert!(ids.insert(mode.shader_id()), "{name}: id used twice");
    }
    for t in engine::Tonemap::ALL {
        let name = constant("TONEMAP", t.name());
        assert_eq!(wgsl_u32(&tonemap, &name), Some(t.shader_id()), "{name} in tonemap.wgsl");
    }
    for v in engine::Visibility::ALL {
        let name = constant("VISIBILITY", v.name());
        assert_eq!(wgsl_u32(&pbr, &name), Some(v.shader_id()), "{name} in brdf.wgsl");
    }
    for d in engine::Diffuse::ALL {
        let name = constant("DIFFUSE", d.name());
        assert_eq!(wgsl_u32(&pbr, &name), Some(d.shader_id()), "{name} in brdf.wgsl");
    }
    for d in [engine::Display::Radiance, engine::Display::Color, engine::Display::Raw] {
        let name = constant("DISPLAY", &format!("{d:?}"));
        assert_eq!(wgsl_u32(&tonemap, &name), Some(d.shader_id()), "{name} in tonemap.wgsl");
    }
}

/// The fields of `buffer` that `source` reads (`buffer.field`, comments left out); for an array
/// field indexed in place (`lights.lights[i].kind`), the element's field after it.
fn fields_read(source: &str, buffer: &str) -> BTreeSet<String> {
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut fields = BTreeSet::new();
    for line in source.lines() {
        let code = line.split("//").next().unwrap_or("");
        let pattern = format!("{buffer}.");
        let mut from = 0;
        while let Some(at) = code[from..].find(&pattern).map(|i| i + from) {
            from = at + pattern.len();
            if code[..at].chars().next_back().is_some_and(|c| ident(c) || c == '.') {
                continue;
            }
            let rest = &code[from..];
            let mut field: String = rest.chars().take_while(|&c| ident(c)).collect();
            let after = &rest[field.len()..];
            if let Some(close) = after.strip_prefix('[').and_then(|a| a.find("].")) {
                let element: String = after[close + 3..].chars().take_while(|&c| ident(c)).collect();
                field = format!("{field}[].{element}");
            }
            fields.insert(field);
        }
    }
    fields
}

#[test]
fn storage_buffers_are_read_only_for_the_values_branches_read() {
    // llvmpipe loads storage lane by lane and a uniform once; lavapipe specialises (and leaks)
    // shaders on uniform values that branches read (engine/src/render/bindings.rs,
    // storage_entry). So these buffers are bound twice, and their storage binding is read only
    // for control values; the data comes from `frame_data`, `lights_data`, `environment_data`
    // and `params_data`.
    let control: [(&str, &[&str]); 4] = [
        // viewport_size: the transmission's test for the probe's one-pixel frame.
        (
            "frame",
            &["shading", "shading_b", "wipe_split", "left_is_data", "right_is_data", "shadow_light", "viewport_size"],
        ),
        ("lights", &["count", "lights[].kind", "lights[].range", "lights[].shadow_view", "lights[].shadow_views"]),
        ("environment", &["background_mode", "sun_disc", "skybox_source", "skybox_panorama"]),
        ("params", &["curve", "curve_b", "display", "display_b"]),
    ];
    for source in [&shaders::PBR, &shaders::TONEMAP_MULTISAMPLED, &shaders::TONEMAP_SINGLE] {
        let text = source.source();
        for (buffer, allowed) in control {
            let data: Vec<String> =
                fields_read(&text, buffer).into_iter().filter(|f| !allowed.contains(&f.as_str())).collect();
            assert!(
                data.is_empty(),
                "{} reads {buffer}.{data:?} from storage: read data from {buffer}_data",
                source.name
            );
        }
        for data in ["frame_data", "environment_data"] {
            assert!(!fields_read(&text, data).is_empty(), "{} reads nothing from {data}", source.name);
        }
    }
    // The scanner itself: a data read is seen, a control read and a comment are not.
    let sample =
        "let a = environment.sun_disc; // environment.zenith\nlet b = lights.lights[i].color + environment.ibl_scale;";
    assert_eq!(fields_read(sample, "environment"), BTreeSet::from(["sun_disc".to_string(), "ibl_scale".to_string()]));
    assert_eq!(fields_read(sample, "lights"), BTreeSet::from(["lights[].color".to_string()]));
}
