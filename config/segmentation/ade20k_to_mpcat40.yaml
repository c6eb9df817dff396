# ADE20K (SceneParsing 150, the id2label of the ADE20K Mask2Former checkpoints) -> LocalNav mpcat40.
# Used by the segmenter node (nodes/segmenter.py, parameter mapping_path). Names are normalised
# before lookup (first synonym, lower case, spaces -> '_'), so "chest of drawers" already matches
# mpcat40's chest_of_drawers and needs no line here; only renames are listed. Every model class
# neither listed nor named like a label-space entry falls to `void` (0) and is logged once at load.
mapping:
  windowpane: window
  painting: picture
  poster: picture
  armchair: chair
  swivel chair: chair
  seat: seating
  bench: seating
  ottoman: seating
  desk: table
  coffee table: table
  pool table: table
  countertop: counter
  kitchen island: counter
  wardrobe: cabinet
  case: cabinet
  buffet: furniture
  shelf: shelving
  bookcase: bookshelf
  pillow: cushion
  lamp: lighting
  light: lighting
  chandelier: lighting
  sconce: lighting
  flower: plant
  pot: potted_plant
  stairway: stairs
  step: stairs
  bannister: railing
  blind: blinds
  screen door: door
  television receiver: tv_monitor
  monitor: tv_monitor
  crt screen: tv_monitor
  screen: tv_monitor
  computer: laptop
  stove: oven
  dishwasher: appliances
  washer: appliances
  radiator: appliances
  fan: appliances
  apparel: clothes
  rug: floor
  bulletin board: board_panel
  box: objects
  book: objects
  bottle: objects
  basket: objects
  bag: objects
  plate: objects
  glass: objects
  clock: objects
  tray: objects
