# The paper's navigation experiment (Li et al. 2026, section 3) on homenav's built-in home map.
# The paper's map and obstacle positions are not published: this map is homenav's own, and the two
# obstacles are placed so that each crosses the global path (living room; top-right room).
name: paper-home
map: home
start: [0.5, 0.5]
goal: [7.5, 7.1]
seed: 0
obstacles:
  - {start: [0.6, 2.1], end: [4.0, 2.1], radius_m: 0.2, speed_mps: [0.5, 1.0]}
  - {start: [6.65, 5.9], end: [6.65, 7.1], radius_m: 0.2, speed_mps: [0.5, 1.0]}
obstacle_redraw_period_s: 1.0
planner: adaptive-jps
strategy: look-ahead
policy: fuzzy
limits: {time_s: 60, goal_tolerance_m: 0.2, sensing_range_m: 3.0}
