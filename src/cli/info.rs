//! `illum info`: the Vulkan devices, the chosen one, its driver and the limits illum checks.

use anyhow::{Context as _, Result};
use illum::gpu::Context;

use super::{check_validation, GpuArgs};

pub(super) fn run(gpu: &GpuArgs) -> Result<()> {
    let options = gpu.options();
    let context = Context::new(&options).context("cannot set up Vulkan")?;
    let chosen = context.device_info();
    println!("devices:");
    for device in context.devices()? {
        let mark = if device.index == chosen.index {
            "*"
        } else {
            " "
        };
        println!(
            "  {mark} {}: {} ({})",
            device.index, device.name, device.kind
        );
    }
    println!("chosen: {} ({})", chosen.name, chosen.kind);
    println!("  Vulkan API:           {}", chosen.api_version);
    println!(
        "  driver:               {} {}",
        chosen.driver_name, chosen.driver_info
    );
    println!("  maxImageDimension2D:  {}", chosen.max_image_dimension_2d);
    println!(
        "  maxFramebuffer:       {} x {}",
        chosen.max_framebuffer_width, chosen.max_framebuffer_height
    );
    println!(
        "  maxUniformBufferRange: {}",
        chosen.max_uniform_buffer_range
    );
    println!("  maxPushConstantsSize: {}", chosen.max_push_constants_size);
    let samples: Vec<String> = chosen.sample_counts.iter().map(u32::to_string).collect();
    println!("  MSAA sample counts:   {}", samples.join(", "));
    for (index, flags) in chosen.memory_types.iter().enumerate() {
        println!("  memory type {index}:        {flags:?}");
    }
    // Where illum's buffers go (StaticMemory::Auto; gpu-allocator picks the type for each use).
    let meshes = if chosen.unified_memory {
        "host-visible, written in place (unified memory: every device-local type is host-visible)"
    } else {
        "device-local, through a staging copy"
    };
    println!("  meshes:               {meshes}");
    println!("  uniforms, lights:     host-visible (written every frame)");
    println!("  textures, images:     device-local");
    println!(
        "  validation:           {}",
        if context.validation() { "on" } else { "off" }
    );
    let messages = context.validation_messages();
    drop(context);
    check_validation(&messages, "")
}
