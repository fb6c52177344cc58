//! `illum view SCENE` (feature `viewer`): the scene in a window (winit, X11), drawn by the same lit
//! pass as `illum render` and shown with the same 8-bit encoding, an orbit and zoom camera on the
//! mouse, and the scene reloaded when its file or its meshes change.
//!
//! - `surface`: the window and its `VkSurfaceKHR`; `swapchain`: format choice, acquire, present,
//!   recreation; `target`: the viewer's RGBA32F colour and depth images at the window's size;
//!   `frames`: two frames in flight, each recording the lit pass into the target
//!   (`Renderer::record`) and a blit into the acquired image (and, for `--screenshot`, a copy of
//!   that image to the host before it is presented); `orbit`: the camera maths; `watch`: change
//!   detection.
//! - **Synchronisation.** A frame waits only for the fence of the frame that last used its slot,
//!   never for the device; that wait is also what `Renderer::record`'s frame rule asks of its
//!   frame numbers (`frames`). Recreating the swapchain (a resize) waits for both frames and for
//!   the queue, since presents have no fence.
//! - **Scene changes.** A loaded scene is uploaded once, as a `LiveScene` (`Renderer::prepare_live`:
//!   meshes, and a set of uniforms per frame in flight). A drag, a zoom or `R` moves its camera
//!   (`LiveScene::set_camera`: the next frame writes its own uniform slot, nothing is created); a
//!   resize recreates the swapchain and the target, not the scene (the target's size decides the
//!   projection's aspect). A reload uploads the new scene, after checking it against the device's
//!   limits at the window's size, and hands the old one to `Renderer::retire`, which keeps it until
//!   the frames that used it are complete. A target replaced (new size, sample count or depth
//!   convention) has its framebuffers retired (`Renderer::forget_view`) and lives on in the slots
//!   of the frames still using it.
//! - **Lifetime.** The window state (frames, then the target, swapchain, then surface and window)
//!   goes first, then the scene, the renderer (with what it retired) and the context, so every
//!   Vulkan object precedes its device.

mod content;
mod frames;
mod orbit;
mod surface;
mod swapchain;
mod target;
mod watch;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ash::vk;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use crate::gpu::device::Device;
use crate::gpu::{Context, ContextOptions, Extensions, ValidationMessages};
use crate::render::Renderer;
use crate::scene::{ModelOptions, OutputFormat, Scene};
use crate::{Error, Result};
use content::{load, Content};
use frames::{Capture, Frames, Outcome, FRAMES_IN_FLIGHT};
use surface::Surface;
use swapchain::{Fit, Swapchain};
use target::{TargetShape, ViewTarget};

/// How often the scene's files are checked for changes.
const POLL_INTERVAL: Duration = Duration::from_millis(100);
/// Pixels of a touchpad scroll that make one wheel notch.
const PIXELS_PER_NOTCH: f64 = 50.0;
/// With `resize`, frames past `frames` allowed for the window to take the new size.
const RESIZE_GRACE_FRAMES: u64 = 600;

/// What `illum view` is asked to do.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// The scene file, or a model file in its place.
    pub scene: PathBuf,
    /// For a model file: its camera, samples and the size its auto camera frames (the window's).
    pub model: ModelOptions,
    /// Validation and device choice.
    pub gpu: ContextOptions,
    /// The window's initial inner size in pixels; `None`: the scene's image size.
    pub size: Option<(u32, u32)>,
    /// Exit after presenting this many frames, drawing continuously until then; `None`: draw when
    /// something changes, until the window is closed.
    pub frames: Option<u64>,
    /// Testing: ask for this window size half-way through `frames`; the last frame is drawn at it.
    pub resize: Option<(u32, u32)>,
    /// Testing: exit at the first frame presented after this many successful reloads.
    pub exit_after_reloads: Option<u64>,
    /// Write the last presented frame (copied from the swapchain image) to this PNG. When the
    /// session ends by itself (`frames`, `exit_after_reloads`) only that frame is copied; when the
    /// window is closed, every frame is, since any may be the last.
    pub screenshot: Option<PathBuf>,
}

/// What a viewer session did.
#[derive(Debug, Clone)]
pub struct ViewSummary {
    /// Frames presented.
    pub frames: u64,
    /// Swapchains made after the first (resizes, out-of-date or suboptimal swapchains, a reload
    /// that changed the encoding).
    pub recreations: u64,
    /// Successful reloads.
    pub reloads: u64,
    /// Scenes uploaded (`Renderer::prepare_live`): the first and one per reload; camera moves and
    /// resizes upload nothing.
    pub uploads: u64,
    /// Lit-pass targets made: the first, and one per size (or sample count, or depth convention)
    /// drawn at since.
    pub targets: u64,
    /// The last frame's size in pixels.
    pub size: (u32, u32),
    /// The last frame's eye (world space) when the mouse had moved the camera off the file's.
    pub eye: Option<[f64; 3]>,
    /// Every validation message of the session, device and instance destruction included.
    pub messages: Arc<ValidationMessages>,
}

fn window_error<E: std::fmt::Display>(what: &'static str) -> impl FnOnce(E) -> Error {
    move |e| Error::Window {
        what,
        message: e.to_string(),
    }
}

/// Opens the window and runs until it is closed (or `frames`/`exit_after_reloads` are done); writes
/// the screenshot, if asked, after every GPU object is gone.
pub fn run(options: &ViewOptions) -> Result<ViewSummary> {
    let scene = load(&options.scene, &options.model)?;
    let event_loop = EventLoop::new().map_err(window_error(
        "cannot connect to the display (is DISPLAY set?)",
    ))?;
    let extensions = Extensions {
        instance: surface::required_extensions(&event_loop)?,
        device: vec![ash::khr::swapchain::NAME],
    };
    let context = Context::with_extensions(&options.gpu, &extensions)?;
    let messages = context.validation_messages();
    let mut app = App::new(options, context, scene)?;
    event_loop
        .run_app(&mut app)
        .map_err(window_error("the window's event loop failed"))?;
    let (error, capture, stats) = (
        app.error.take(),
        app.capture.take(),
        std::mem::take(&mut app.stats),
    );
    drop(app);
    if let Some(error) = error {
        return Err(error);
    }
    if let Some(path) = &options.screenshot {
        let capture = capture.ok_or_else(|| Error::Output {
            path: path.clone(),
            message: "no screenshot: the window was closed before the last frame".to_string(),
        })?;
        crate::output::write_rgba8(path, &capture.rgba, capture.width, capture.height)?;
    }
    Ok(ViewSummary {
        frames: stats.presented,
        recreations: stats.recreations,
        reloads: stats.reloads,
        uploads: stats.uploads,
        targets: stats.targets,
        size: stats.size,
        eye: stats.eye.map(|e| e.to_array()),
        messages,
    })
}

#[derive(Debug, Default)]
struct Stats {
    presented: u64,
    recreations: u64,
    reloads: u64,
    uploads: u64,
    targets: u64,
    size: (u32, u32),
    eye: Option<glam::DVec3>,
    resize_requested: bool,
    /// Whether the first frame with a moved camera was announced.
    moved_announced: bool,
}

/// The window and what presents to it. Field order is drop order.
struct WindowState {
    frames: Frames,
    /// The lit pass's target; `None` until the first frame.
    target: Option<Arc<ViewTarget>>,
    /// Targets made so far.
    targets: u64,
    swapchain: Swapchain,
    surface: Surface,
    recreate: bool,
}

impl WindowState {
    fn new(device: &Arc<Device>, window: Window, output: OutputFormat) -> Result<WindowState> {
        let size = window.inner_size();
        let surface = Surface::new(device, Arc::new(window))?;
        let swapchain = Swapchain::new(device, &surface, extent_of(size), output, None)?;
        Ok(WindowState {
            frames: Frames::new(device)?,
            target: None,
            targets: 0,
            swapchain,
            surface,
            recreate: false,
        })
    }

    fn window(&self) -> &Window {
        self.surface.window()
    }

    /// A new swapchain at the window's size for `output`, once nothing uses the old one.
    fn recreate(&mut self, device: &Arc<Device>, output: OutputFormat) -> Result<()> {
        self.frames.wait_all()?;
        // The old swapchain waits for its presents when it is dropped below.
        let size = extent_of(self.window().inner_size());
        let swapchain = Swapchain::new(device, &self.surface, size, output, Some(&self.swapchain))?;
        self.swapchain = swapchain;
        self.recreate = false;
        Ok(())
    }

    /// The target for `shape`, made anew (the old one's framebuffers retired) when it differs.
    fn target(
        &mut self,
        device: &Arc<Device>,
        renderer: &mut Renderer,
        shape: TargetShape,
    ) -> Result<Arc<ViewTarget>> {
        if let Some(target) = &self.target {
            if target.shape() == shape {
                return Ok(Arc::clone(target));
            }
            target.forget(renderer);
        }
        // The frames still using the old target keep it until their fences.
        self.target = None;
        let target = Arc::new(ViewTarget::new(device, shape)?);
        self.target = Some(Arc::clone(&target));
        self.targets += 1;
        Ok(target)
    }
}

fn extent_of(size: PhysicalSize<u32>) -> vk::Extent2D {
    vk::Extent2D {
        width: size.width,
        height: size.height,
    }
}

struct App<'a> {
    // Field order is drop order: the window state, then the scene, the renderer, the context.
    window: Option<WindowState>,
    content: Content,
    renderer: Renderer,
    context: Context,
    options: &'a ViewOptions,
    stats: Stats,
    capture: Option<Capture>,
    error: Option<Error>,
    next_poll: Instant,
    dragging: bool,
    cursor: Option<(f64, f64)>,
}

impl<'a> App<'a> {
    fn new(options: &'a ViewOptions, context: Context, scene: Scene) -> Result<App<'a>> {
        let renderer = Renderer::with_frames_in_flight(&context, FRAMES_IN_FLIGHT)?;
        Ok(App {
            window: None,
            content: Content::new(&options.scene, &options.model, scene),
            renderer,
            context,
            options,
            stats: Stats::default(),
            capture: None,
            error: None,
            next_poll: Instant::now() + POLL_INTERVAL,
            dragging: false,
            cursor: None,
        })
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, error: Error) {
        self.error.get_or_insert(error);
        event_loop.exit();
    }

    /// Draws continuously (for `frames`) rather than on change.
    fn continuous(&self) -> bool {
        self.options.frames.is_some() && self.options.exit_after_reloads.is_none()
    }

    fn request_redraw(&self) {
        if let Some(window) = &self.window {
            window.window().request_redraw();
        }
    }

    fn open_window(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let (width, height) = self.options.size.unwrap_or((
            self.content.scene.image.width,
            self.content.scene.image.height,
        ));
        let name = self
            .options
            .scene
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let attributes = Window::default_attributes()
            .with_title(format!("illum: {name}"))
            .with_inner_size(PhysicalSize::new(width, height))
            .with_resizable(true);
        let window = event_loop
            .create_window(attributes)
            .map_err(window_error("cannot open the window"))?;
        let state = WindowState::new(&self.context.device, window, self.content.output())?;
        state.window().request_redraw();
        self.window = Some(state);
        Ok(())
    }

    /// Whether the frame about to be drawn at `extent` ends the session.
    fn is_last_frame(&self, extent: vk::Extent2D) -> bool {
        if let Some(reloads) = self.options.exit_after_reloads {
            return self.stats.reloads >= reloads;
        }
        let Some(frames) = self.options.frames else {
            return false;
        };
        if self.stats.presented + 1 < frames {
            return false;
        }
        match self.options.resize {
            None => true,
            Some((width, height)) => {
                self.stats.resize_requested && (extent.width, extent.height) == (width, height)
            }
        }
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let Some(state) = &mut self.window else {
            return Ok(());
        };
        let size = state.window().inner_size();
        if size.width == 0 || size.height == 0 {
            // Minimised: nothing to present to.
            return Ok(());
        }
        let output = self.content.output();
        if state.recreate || state.swapchain.output() != output {
            state.recreate(&self.context.device, output)?;
            self.stats.recreations += 1;
        }
        let extent = state.swapchain.extent();
        let shape = self.content.target_shape(extent);
        let target = state.target(&self.context.device, &mut self.renderer, shape)?;
        let last = self.is_last_frame(extent);
        let ends_by_itself =
            self.options.frames.is_some() || self.options.exit_after_reloads.is_some();
        let capture = self.options.screenshot.is_some() && (last || !ends_by_itself);
        let continuous = self.continuous();
        let live = self.content.live(&mut self.renderer)?;
        let Some(state) = &mut self.window else {
            return Ok(());
        };
        match state
            .frames
            .draw(&mut self.renderer, live, &target, &state.swapchain, capture)?
        {
            Outcome::OutOfDate => {
                state.recreate = true;
                state.window().request_redraw();
                return Ok(());
            }
            Outcome::Presented(fit) => state.recreate |= fit != Fit::Good,
        }
        self.stats.presented += 1;
        self.stats.size = (extent.width, extent.height);
        self.stats.uploads = self.content.uploads;
        self.stats.targets = state.targets;
        // The camera the frame was drawn with.
        self.stats.eye = self
            .content
            .orbit
            .as_ref()
            .map(|_| self.content.scene.camera.eye);
        if !self.content.announced {
            self.content.announced = true;
            println!(
                "illum view: showing {} at {}x{}",
                self.content.path.display(),
                extent.width,
                extent.height
            );
        }
        if self.stats.eye.is_some() && !self.stats.moved_announced {
            self.stats.moved_announced = true;
            println!("illum view: camera moved (R: back to the file's camera)");
        }
        if last {
            self.capture = state.frames.take_capture()?;
            event_loop.exit();
            return Ok(());
        }
        if let (Some(frames), Some((width, height))) = (self.options.frames, self.options.resize) {
            if !self.stats.resize_requested && self.stats.presented >= frames / 2 {
                self.stats.resize_requested = true;
                // Applied when the window system says so (a Resized event), not necessarily now.
                let _ = state
                    .window()
                    .request_inner_size(PhysicalSize::new(width, height));
            }
            if self.stats.presented > frames + RESIZE_GRACE_FRAMES {
                return Err(Error::Window {
                    what: "cannot resize the window",
                    message: format!(
                        "asked for {width}x{height}; still {}x{} after {} frames",
                        extent.width, extent.height, self.stats.presented
                    ),
                });
            }
        }
        if continuous {
            state.window().request_redraw();
        }
        Ok(())
    }

    fn reload(&mut self) {
        let extent = self.window.as_ref().map_or(
            vk::Extent2D {
                width: self.content.scene.image.width,
                height: self.content.scene.image.height,
            },
            |w| w.swapchain.extent(),
        );
        match self.content.reload(&mut self.renderer, extent) {
            Ok(()) => {
                self.stats.reloads += 1;
                println!("illum view: reloaded {}", self.content.path.display());
                self.request_redraw();
            }
            Err(error) => {
                eprintln!("error: {error}");
                eprintln!("illum view: still showing the last scene that loaded");
            }
        }
    }

    fn on_window_event(&mut self, event_loop: &ActiveEventLoop, event: WindowEvent) -> Result<()> {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                match event.logical_key.as_ref() {
                    Key::Named(NamedKey::Escape) | Key::Character("q") => event_loop.exit(),
                    Key::Character("r") => {
                        // Back to the file's camera.
                        self.content.reset_camera();
                        self.request_redraw();
                    }
                    _ => {}
                }
            }
            WindowEvent::Resized(_) => {
                if let Some(state) = &mut self.window {
                    state.recreate = true;
                }
                self.request_redraw();
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => self.dragging = state == ElementState::Pressed,
            WindowEvent::CursorMoved { position, .. } => {
                let now = (position.x, position.y);
                if let (true, Some(before)) = (self.dragging, self.cursor) {
                    self.content
                        .camera_moved()
                        .drag(now.0 - before.0, now.1 - before.1);
                    self.request_redraw();
                }
                self.cursor = Some(now);
            }
            WindowEvent::CursorLeft { .. } => self.cursor = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let notches = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / PIXELS_PER_NOTCH,
                };
                self.content.camera_moved().zoom(notches);
                self.request_redraw();
            }
            WindowEvent::RedrawRequested => self.redraw(event_loop)?,
            _ => {}
        }
        Ok(())
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(error) = self.open_window(event_loop) {
                self.fail(event_loop, error);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        if let Err(error) = self.on_window_event(event_loop, event) {
            self.fail(event_loop, error);
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let now = Instant::now();
        if now >= self.next_poll {
            self.next_poll = now + POLL_INTERVAL;
            if self.content.watcher.changed() {
                self.reload();
            }
        }
        event_loop.set_control_flow(if self.continuous() {
            ControlFlow::Poll
        } else {
            ControlFlow::WaitUntil(self.next_poll)
        });
    }

    fn exiting(&mut self, _: &ActiveEventLoop) {
        // Closed by the user with `--screenshot`: every frame was captured, keep the last.
        if let Some(state) = &mut self.window {
            if self.capture.is_none() && self.error.is_none() {
                match state.frames.take_capture() {
                    Ok(capture) => self.capture = capture,
                    Err(error) => self.error = Some(error),
                }
            }
        }
        // The GPU objects go now, in order, while the window system is still up; the renderer
        // forgets the target's framebuffers first.
        if let Some(target) = self.window.as_mut().and_then(|w| w.target.take()) {
            target.forget(&mut self.renderer);
        }
        self.window = None;
    }
}
