# FourierSeries: three-harmonic fit of one Euler angle over one wingbeat.
#
# Model (t_hat = non-dimensional time, t_hat = t * f, one unit per wingbeat):
#   q(t_hat) = a0 + sum_{i=1..3} amplitude[i-1] * sin(frequency * i * t_hat + phase[i-1])
# Units SI (REP 103): rad.

# Mean value (rad).
float64 a0

# Fundamental angular frequency in rad per unit of non-dimensional time
# (2*pi = once per wingbeat).
float64 frequency

# Amplitudes of harmonics 1, 2, 3 (rad).
float64[3] amplitude

# Phases of harmonics 1, 2, 3 (rad).
float64[3] phase
