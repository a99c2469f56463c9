# The USV pursuit-evasion game with the defaults of shared/spec/usv_pursuit.md (v1).
# Use as environment parameters: prefmarl rollout --env-config configs/usv_pursuit.yaml ...
# Every key is a parameter of the `usv_pursuit` environment (prefmarl describe environment usv_pursuit).
area_half_width: 1700.0          # m; operating square [-L, L]^2 (binds pursuers only)
island_radius: 120.0             # m; island disc at the origin, the evaders' target
dt: 1.0                          # s
max_steps: 300                   # reaching it is a timeout, which counts as success
num_pursuers: 5
num_evaders: 5
pursuer_speed_kn: 25.0           # 12.8611 m/s
evader_speed_kn: 35.0            # 18.0056 m/s
pursuer_life: 3
evader_life: 3
detection_range: 1500.0          # m
attack_range: 150.0              # m
pursuer_spawn_radius: 200.0      # m; pursuer k at angle 2*pi*k/n
evader_spawn_radius_min: 1650.0  # m; evader radius drawn uniformly from [min, max]
evader_spawn_radius_max: 1900.0
heading_actions: [-0.19634954084936207, 0.0, 0.19634954084936207]  # rad: -pi/16, 0, +pi/16
max_turn_rate: 0.19634954084936207  # rad/s: pi/16
evaders_attack: false
reward_win: 10.0
reward_lose: -10.0
reward_collision: -5.0
reward_intercept: 1.0
evader_policy: rush
