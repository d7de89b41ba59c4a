# A office floor drawn by `veer map generate --kind office --seed 1` (crates/veer-sim/src/map/generate.rs): 0.68 m corridor past three rooms (doors 0.30-0.40 m), a right-angle corner left into a 0.56 m corridor with a 0.36 m fire door 0.52 m after it, and a leg slanted 37 degrees
image: office-1.pgm
resolution: 0.02
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
