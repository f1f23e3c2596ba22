//! Keyboard focus on an X server that nobody manages: with no window manager (a bare Xvfb, a
//! kiosk screen for a demo) no window is given the focus, and the window would get no key
//! presses until something focused it.

/// Gives the window the X input focus when nothing holds it (no window manager hands it out).
/// Returns whether to stop trying: it was given, someone else manages focus, or the window is
/// not an X11 one (Wayland, a test harness); `false` when the window could not take it yet
/// (it is mapped after the first frames).
pub(super) fn take_if_unmanaged(frame: &eframe::Frame) -> bool {
    #[cfg(target_os = "linux")]
    {
        use eframe::wgpu::rwh::{HasWindowHandle, RawWindowHandle};
        let Ok(handle) = frame.window_handle() else {
            return true;
        };
        let window = match handle.as_raw() {
            RawWindowHandle::Xlib(h) => h.window as u32,
            RawWindowHandle::Xcb(h) => h.window.get(),
            _ => return true,
        };
        match x11::focus_if_unmanaged(window) {
            Ok(true) => {
                tracing::info!(
                    target: "hexacal",
                    "no window held the keyboard focus: the window took it"
                );
                true
            }
            Ok(false) => true,
            // Not mapped yet, most likely: the next frame tries again.
            Err(_) => false,
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = frame;
        true
    }
}

#[cfg(target_os = "linux")]
mod x11 {
    use x11rb::protocol::xproto::{ConnectionExt, InputFocus};

    /// `Ok(true)` when the window took the focus, `Ok(false)` when another window holds it;
    /// an error when the server refused or the focus did not move.
    pub(super) fn focus_if_unmanaged(window: u32) -> Result<bool, Box<dyn std::error::Error>> {
        let (conn, _) = x11rb::connect(None)?;
        // 0 is None and 1 PointerRoot: no window holds the focus.
        let focus = conn.get_input_focus()?.reply()?.focus;
        if focus > 1 {
            return Ok(false);
        }
        conn.set_input_focus(InputFocus::PARENT, window, x11rb::CURRENT_TIME)?
            .check()?;
        if conn.get_input_focus()?.reply()?.focus != window {
            return Err("the focus did not move".into());
        }
        Ok(true)
    }
}
