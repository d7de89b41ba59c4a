# A mall floor drawn by `veer map generate --kind mall --seed 2` (crates/veer-sim/src/map/generate.rs): a 4.9 m x 3.1 m hall with 6 shop fronts, 6 pillars of 0.12 m radius, 4 tables, the far wall slanted 16 degrees
image: mall-2.pgm
resolution: 0.02
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
