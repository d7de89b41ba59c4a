# A mall floor drawn by `veer map generate --kind mall --seed 1` (crates/veer-sim/src/map/generate.rs): a 5.4 m x 3.2 m hall with 6 shop fronts, 6 pillars of 0.12 m radius, 5 tables, the far wall slanted 18 degrees
image: mall-1.pgm
resolution: 0.02
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
