//! Command pools, command buffers, fences and semaphores: the building blocks of
//! [`FrameRing`](super::frame_ring::FrameRing), through which every submission goes. Work is
//! recorded into a command buffer from a pool, submitted with a fence, and the fence is waited
//! before anything the work touched is read on the host or destroyed. Nothing waits on the whole
//! device.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
#[cfg(feature = "viewer")]
use super::handle::destroy_semaphore;
use super::handle::{destroy_command_pool, destroy_fence, Owned};
use crate::error::vk_err;
use crate::Result;

/// A resettable command pool on the graphics queue family. Its command buffers are freed with it.
pub(crate) struct CommandPool {
    pool: Owned<vk::CommandPool>,
    device: Arc<Device>,
}

impl CommandPool {
    pub(crate) fn new(device: &Arc<Device>, name: &str) -> Result<CommandPool> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create info for this device.
        let raw = unsafe { device.raw.create_command_pool(&info, None) }
            .map_err(vk_err("vkCreateCommandPool"))?;
        Ok(CommandPool {
            pool: Owned::new(device, raw, name, destroy_command_pool),
            device: Arc::clone(device),
        })
    }

    /// A primary command buffer, freed when the pool is dropped.
    pub(crate) fn allocate(&self, name: &str) -> Result<vk::CommandBuffer> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.pool.raw())
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is live; access to it is single-threaded (&self of a non-Sync use).
        let buffers = unsafe { self.device.raw.allocate_command_buffers(&info) }
            .map_err(vk_err("vkAllocateCommandBuffers"))?;
        let cmd = buffers[0];
        self.device.set_name(cmd, name);
        Ok(cmd)
    }
}

/// A fence guarding one submission.
pub(crate) struct Fence {
    fence: Owned<vk::Fence>,
    device: Arc<Device>,
}

impl Fence {
    pub(crate) fn new(device: &Arc<Device>, name: &str) -> Result<Fence> {
        let info = vk::FenceCreateInfo::default();
        // SAFETY: valid create info.
        let raw =
            unsafe { device.raw.create_fence(&info, None) }.map_err(vk_err("vkCreateFence"))?;
        Ok(Fence {
            fence: Owned::new(device, raw, name, destroy_fence),
            device: Arc::clone(device),
        })
    }

    /// Submits `cmd` (fully recorded) to the graphics queue, signalling this fence.
    pub(crate) fn submit(&self, cmd: vk::CommandBuffer) -> Result<()> {
        let cmds = [cmd];
        // SAFETY: cmd is executable; no semaphores.
        unsafe { self.queue_submit(vk::SubmitInfo::default().command_buffers(&cmds)) }
    }

    /// Submits `submit` to the graphics queue, signalling this fence.
    ///
    /// # Safety
    /// Its command buffers are executable; its semaphores are this device's, the waited ones
    /// signalled or pending, the signalled ones unsignalled with no pending wait.
    unsafe fn queue_submit(&self, submit: vk::SubmitInfo) -> Result<()> {
        let queue = self.device.queue()?;
        // SAFETY: the queue is locked; the caller's contract; the fence is unsignalled and unused.
        unsafe { (self.device.raw).queue_submit(*queue, &[submit], self.fence.raw()) }
            .map_err(vk_err("vkQueueSubmit"))
    }

    /// Submits `cmd` like [`Fence::submit`], first waiting for each semaphore of `waits` at its stage
    /// and signalling `signals` when done (the viewer's acquire and present semaphores).
    #[cfg(feature = "viewer")]
    pub(crate) fn submit_with_semaphores(
        &self,
        cmd: vk::CommandBuffer,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
    ) -> Result<()> {
        let cmds = [cmd];
        let (wait_semaphores, wait_stages): (Vec<_>, Vec<_>) = waits.iter().copied().unzip();
        let submit = vk::SubmitInfo::default()
            .command_buffers(&cmds)
            .wait_semaphores(&wait_semaphores)
            .wait_dst_stage_mask(&wait_stages)
            .signal_semaphores(signals);
        // SAFETY: the caller passes semaphores of this device that the submission may wait on
        // (signalled or pending) and signal (unsignalled, no pending wait).
        unsafe { self.queue_submit(submit) }
    }

    /// Blocks until the submission completes, then resets the fence for reuse.
    pub(crate) fn wait_and_reset(&self) -> Result<()> {
        let fences = [self.fence.raw()];
        // SAFETY: the fence belongs to this device.
        unsafe {
            self.device
                .raw
                .wait_for_fences(&fences, true, u64::MAX)
                .map_err(vk_err("vkWaitForFences"))?;
            self.device
                .raw
                .reset_fences(&fences)
                .map_err(vk_err("vkResetFences"))
        }
    }
}

/// A binary semaphore, named `name`.
#[cfg(feature = "viewer")]
pub(crate) fn semaphore(device: &Arc<Device>, name: &str) -> Result<Owned<vk::Semaphore>> {
    let info = vk::SemaphoreCreateInfo::default();
    // SAFETY: valid create info.
    let raw =
        unsafe { device.raw.create_semaphore(&info, None) }.map_err(vk_err("vkCreateSemaphore"))?;
    Ok(Owned::new(device, raw, name, destroy_semaphore))
}

/// Begins one-time recording of `cmd`.
pub(crate) fn begin(device: &Device, cmd: vk::CommandBuffer) -> Result<()> {
    let info =
        vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    // SAFETY: cmd is not pending (its previous submission's fence was waited).
    unsafe { device.raw.begin_command_buffer(cmd, &info) }.map_err(vk_err("vkBeginCommandBuffer"))
}

/// Ends recording of `cmd`.
pub(crate) fn end(device: &Device, cmd: vk::CommandBuffer) -> Result<()> {
    // SAFETY: cmd is recording.
    unsafe { device.raw.end_command_buffer(cmd) }.map_err(vk_err("vkEndCommandBuffer"))
}

/// What one compute dispatch binds: its pipeline and layout, descriptor set 0 and the push
/// constants (at offset 0, compute stage).
pub(crate) struct ComputeBindings<'a> {
    pub(crate) pipeline: vk::Pipeline,
    pub(crate) layout: vk::PipelineLayout,
    pub(crate) set: vk::DescriptorSet,
    pub(crate) push: &'a [u8],
}

/// Records the binding of `bindings` and a dispatch of `groups` workgroups.
///
/// # Safety
/// `cmd` is recording, outside a render pass, and every handle outlives its submission.
pub(crate) unsafe fn dispatch(
    device: &Device,
    cmd: vk::CommandBuffer,
    bindings: &ComputeBindings,
    groups: [u32; 3],
) {
    let raw = &device.raw;
    // SAFETY: the caller's contract.
    unsafe {
        raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, bindings.pipeline);
        raw.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::COMPUTE,
            bindings.layout,
            0,
            &[bindings.set],
            &[],
        );
        raw.cmd_push_constants(
            cmd,
            bindings.layout,
            vk::ShaderStageFlags::COMPUTE,
            0,
            bindings.push,
        );
        raw.cmd_dispatch(cmd, groups[0], groups[1], groups[2]);
    }
}

/// Compute shader writes: the first scope of a barrier after a dispatch.
pub(crate) const COMPUTE_WRITES: (vk::PipelineStageFlags, vk::AccessFlags) = (
    vk::PipelineStageFlags::COMPUTE_SHADER,
    vk::AccessFlags::SHADER_WRITE,
);

/// Records a global memory barrier: `src`'s stages and accesses before `dst`'s.
///
/// # Safety
/// `cmd` is recording, outside a render pass.
pub(crate) unsafe fn memory_barrier(
    device: &Device,
    cmd: vk::CommandBuffer,
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) {
    let barrier = vk::MemoryBarrier::default()
        .src_access_mask(src.1)
        .dst_access_mask(dst.1);
    // SAFETY: the caller's contract.
    unsafe {
        device.raw.cmd_pipeline_barrier(
            cmd,
            src.0,
            dst.0,
            vk::DependencyFlags::empty(),
            &[barrier],
            &[],
            &[],
        );
    }
}
