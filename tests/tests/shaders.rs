//! Shader tests on the CPU: every WGSL module parses and validates with naga, every file in
//! `shaders/` is part of a module, and each GPU mirror struct has the size naga computes for the
//! WGSL struct of the same name.

use std::collections::BTreeSet;
use std::path::Path;

use engine::gpu::shaders;
use engine::ibl::params::IblParams;
use engine::render::uniforms::*;

fn validate(source: &engine::gpu::shaders::ShaderModuleSource) -> (naga::Module, naga::valid::ModuleInfo) {
    let text = source.source();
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

/// Size naga computes for the WGSL struct `name` in `module`.
fn wgsl_size(module: &naga::Module, name: &str) -> u32 {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (handle, _) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no WGSL struct {name}"));
    layouter[handle].size
}

#[test]
fn rust_mirror_structs_match_wgsl_layouts() {
    let (pbr, _) = validate(&shaders::PBR);
    let (tonemap, _) = validate(&shaders::TONEMAP_MULTISAMPLED);
    let (lut, _) = validate(&shaders::IBL_BRDF_LUT);
    let (gather, _) = validate(&shaders::INSTANCES);
    let cases: [(&naga::Module, &str, usize); 9] = [
        (&pbr, "FrameUniforms", size_of::<FrameUniforms>()),
        (&pbr, "GpuLight", size_of::<GpuLight>()),
        (&pbr, "LightsUniform", size_of::<LightsUniform>()),
        (&pbr, "EnvironmentUniforms", size_of::<EnvironmentUniforms>()),
        (&gather, "InstanceData", size_of::<InstanceData>()),
        (&gather, "GatherParams", size_of::<GatherParams>()),
        (&pbr, "MaterialUniforms", size_of::<MaterialUniforms>()),
        (&tonemap, "TonemapUniforms", size_of::<TonemapUniforms>()),
        (&lut, "IblParams", size_of::<IblParams>()),
    ];
    for (module, name, rust) in cases {
        assert_eq!(wgsl_size(module, name) as usize, rust, "{name}: WGSL size vs Rust size");
    }
    assert_eq!(MAX_LIGHTS * size_of::<GpuLight>() + 16, size_of::<LightsUniform>());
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
        ("frame", &["shading", "shading_b", "wipe"]),
        ("lights", &["count", "lights[].kind", "lights[].range"]),
        ("environment", &["mode"]),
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
        "let a = environment.mode.x; // environment.zenith\nlet b = lights.lights[i].color + environment.ibl.x;";
    assert_eq!(fields_read(sample, "environment"), BTreeSet::from(["mode".to_string(), "ibl".to_string()]));
    assert_eq!(fields_read(sample, "lights"), BTreeSet::from(["lights[].color".to_string()]));
}
