name: mÿÿÿÿÿÿÿ"""""""""""""""""""""""""""*""""""""""""""""""""""""""""""""""""""""2""""""""ß
links:
  - {a_mm: 0, alpha_deg: -90, d_mm: 169.2, theta_offset_deg: 0, beta_deg: 0,
     joint_min_deg: -360, joint_max_deg: 360}
  - {a_mm: 425, theta_offset_deg: -90}
  - {a_mm: 392, beta_deg: 0.1}
tool_mm: [0, 0, -88]
