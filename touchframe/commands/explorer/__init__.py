"""The explorer: devices -> input pipeline -> gesture machine -> scene -> renderer, in one app.

Modules, one job each:

- ``loop``      pure scheduling (no kivy, no GL): replay clock, feeding a session up to a time,
                the snapshot a frame shows, the key moments of a replay;
- ``frames``    the offscreen frame (EGL): progressive scene preparation, one frame per snapshot;
- ``worker``    the render thread: latest snapshot in, newest image out, progress text;
- ``recording`` start/stop recording the contacts that reach the session (touch log v1);
- ``headless``  the no-display form of ``touchframe explore``: replay, PNGs, a report;
- ``window``    opening the window: the scene and the device first, then kivy, then the App;
- ``explorer``  the window's collaborators and its actions, without kivy;
- ``hold``      holding a replay at a time until its frame is on screen (the window snapshots);
- ``kivy_app``  the kivy App and its picture widget: input events in, frames out;
- ``gl_bridge`` the image into the kivy window (a Texture), and why not a shared context;
- ``keys``      the key bindings and the on-screen help text;
- ``options``   what the window was asked to do, and ``--device auto``;
- ``pointer``   window mouse/touch events -> contact samples (mouse emulation);
- ``display``   is there a window system that answers (else: headless);
- ``cli``       ``touchframe explore``; ``bench``: ``touchframe bench app``.

Only ``kivy_app`` and ``gl_bridge`` import kivy (and ``window`` its Config, just before), and
only when a window is opened, so the headless path and the tests of the logic never need a
display.
"""
