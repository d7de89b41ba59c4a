# A maze floor drawn by `veer map generate --kind maze --seed 1` (crates/veer-sim/src/map/generate.rs): 4 x 3 offices of 1.08 m joined as a maze by 7 doors (0.30-0.40 m) and 4 openings (0.50-0.70 m)
image: maze-1.pgm
resolution: 0.02
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
