"""Layer 2, media: image files (16-bit PNG too), movie frames, the texture node → pixels
step with its one cache key and the URL gate, and the GIF/MP4 frame writers. No module
here knows a :class:`~pyafx.scene.scene.Scene`, which is why validation and the node
layers above may read pixels.
"""
