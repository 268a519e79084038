# Packaged copy of the project's shared data file zagi_flying_wing.yaml (values unchanged).
# Source: R. W. Beard and T. W. McLain, "Small Unmanned Aircraft: Theory and Practice", Princeton
# University Press, 2012, Appendix E (Zagi flying wing). How uav_sim_node.flying_wing reads each entry,
# and the two corrections it makes (the elevon drag made even in delta_e; C_n_beta recomputed from the
# table's fin derivatives C_Y_beta and C_n_r), is documented in uav_sim_node/flying_wing.py
# (`zagi_parameters`).
# Zagi flying wing: physical and aerodynamic parameters as tabulated in Beard & McLain,
# "Small Unmanned Aircraft: Theory and Practice" (Princeton, 2012), Appendix E (Tables E.1-E.2).
# Paper 000 simulates "full nonlinear models of four small flying wing type Zagi UAVs" built after
# that monograph. Body frame: x forward, y right, z down (the book's convention); angles in rad.
# Control surfaces: elevons mixed into delta_e (pitch) and delta_a (roll); there is no rudder.
physical:
  mass: 1.56          # kg
  Jx: 0.1147          # kg m^2
  Jy: 0.0576
  Jz: 0.1712
  Jxz: 0.0015
  S_wing: 0.2589      # m^2
  b: 1.4224           # m, span
  c: 0.3302           # m, mean chord
  S_prop: 0.0314      # m^2
  rho: 1.2682         # kg/m^3
  k_motor: 20.0
  k_T_p: 0.0
  k_Omega: 0.0
  e: 0.9              # Oswald efficiency
  gravity: 9.81
longitudinal:
  C_L_0: 0.09167
  C_D_0: 0.01631
  C_m_0: -0.02338
  C_L_alpha: 3.5016
  C_D_alpha: 0.2108
  C_m_alpha: -0.5675
  C_L_q: 2.8932
  C_D_q: 0.0
  C_m_q: -1.3990
  C_L_delta_e: 0.2724
  C_D_delta_e: 0.3045
  C_m_delta_e: -0.3254
  C_prop: 1.0
  M: 50.0             # stall blending sharpness
  alpha0: 0.4712      # stall angle, rad
  epsilon: 0.1592
  C_D_p: 0.0254       # parasitic drag
lateral:
  C_Y_0: 0.0
  C_ell_0: 0.0
  C_n_0: 0.0
  C_Y_beta: -0.07359
  C_ell_beta: -0.02854
  C_n_beta: -0.00040
  C_Y_p: 0.0
  C_ell_p: -0.3209
  C_n_p: -0.01297
  C_Y_r: 0.0
  C_ell_r: 0.03066
  C_n_r: -0.00434
  C_Y_delta_a: 0.0
  C_ell_delta_a: 0.1682
  C_n_delta_a: -0.00328
  C_Y_delta_r: 0.0
  C_ell_delta_r: 0.0
  C_n_delta_r: 0.0
