# AAC on the slope with the RLS estimator (this project's converging alternative).
controller: aac
estimator: rls
surface: slope
slope_rate: 0.002
duration: 10.0
