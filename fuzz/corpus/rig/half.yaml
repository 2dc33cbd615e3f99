# Three Intel RealSense D435 depth cameras around a turntable, as in the paper: 0.5 m from the look-at
# point on the axis, at 15, 40 and 65 deg elevation; 72 turntable steps of 5 deg = 216 frames.
# D435 depth at 640x480 (fx ~ 384 px): RMS(z) = z^2 s / (f B), s = 0.08 px, B = 0.05 m.
name: turntable_3x_d435