# A small building floor that veer draws itself (veer_sim::map::building_floor at 0.025 m):
# a 0.7 m corridor along the bottom with a 0.8 m door into each of three rooms, and a 0.9 m
# cross corridor at the right end. map_server format; `VEER_REGENERATE=1 cargo test -p
# veer-sim --test map` rewrites the image.
image: building.pgm
resolution: 0.025
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
