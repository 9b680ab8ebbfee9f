# The numerics (DESIGN.md section 8): the FEM rotor model, control design,
# identification and the campaigns that measure a rig -- pure functions and
# plain structs on Eigen, SLICOT/LAPACK and SUNDIALS. No JSON, network,
# database or I/O (tests/layering.cmake). Targets link upwards into rt/ only
# for the loop the campaigns drive.

amb_module(amb_model numerics/model)
amb_link(amb_model amb_core)

amb_module(amb_design numerics/design)
amb_link(amb_design amb_core ${SLICOT_LIBRARY} ${LAPACK_LIBRARIES} gfortran)

# Rotor-specific design (digital-loop plant, PID defaults, closed-loop
# Campbell) on top of the generic design library and the model.
amb_module(amb_rotor_design numerics/design/rotor)
amb_link(amb_rotor_design amb_design amb_model amb_control)

# Identification: excitation signals, sine fit, G = Y U^+, model validation fit.
amb_module(amb_ident numerics/ident)
amb_link(amb_ident amb_core)

# Campaigns: FRF, run-up, step test on the rig loop (simulated rig as fast as possible).
amb_module(amb_campaign numerics/campaign)
amb_link(amb_campaign amb_ident amb_io amb_rotor_design)


# Calibration to operating data: any rotor parameters fitted to natural
# frequencies, closed-loop critical speeds, FRF entries and run-up amplitude
# ratios (weighted least squares, confidence intervals, identifiability).
amb_module(amb_calibration numerics/calibration)
amb_link(amb_calibration amb_rotor_design amb_model)

# Sweeps: counter-based seeded draws, full and Latin-hypercube grids, rank
# correlation and Pareto sets (the studies themselves live in app/codec/sweep*).
amb_module(amb_sweep numerics/sweep)
amb_link(amb_sweep amb_core)
