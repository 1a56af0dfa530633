# The built-in home map: 40 x 40 cells at 0.2 m (8 m x 8 m). Drawn for homenav; the paper's
# own map is not published. See README "The built-in home map".
map: home.map
resolution: 0.2
origin: [0.0, 0.0]
# Default query (metres, world x right / y up): living-room corner -> kitchen corner.
start_xy_m: [0.5, 0.5]
goal_xy_m: [7.5, 7.1]
