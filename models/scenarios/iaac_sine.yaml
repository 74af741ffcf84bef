# IAAC on the sine surface, paper Table 1 gains (section 4.3).
controller: iaac
surface: sine
sine_amplitude: 0.003
sine_frequency: 0.5
k_e: 2000.0
duration: 10.0
