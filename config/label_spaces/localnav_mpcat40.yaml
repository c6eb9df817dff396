# LocalNav label space: the 42 mpcat40 categories (Matterport3D, MIT license; indices as in
# mpcat40.tsv) followed by open-vocabulary extras from index 42. Hydra label-space layout.
total_semantic_labels: 52
dynamic_labels: []
invalid_labels: [0, 41]
object_labels: [3, 5, 6, 7, 8, 10, 11, 12, 13, 14, 15, 18, 19, 20, 21, 22, 23, 25, 26, 27, 28, 31, 32, 33, 34, 35, 36, 37, 38, 42, 43, 44, 45, 46, 47, 48, 49, 50, 51]
label_names:
  - {label: 0, name: void}
  - {label: 1, name: wall}
  - {label: 2, name: floor}
  - {label: 3, name: chair}
  - {label: 4, name: door}
  - {label: 5, name: table}
  - {label: 6, name: picture}
  - {label: 7, name: cabinet}
  - {label: 8, name: cushion}
  - {label: 9, name: window}
  - {label: 10, name: sofa}
  - {label: 11, name: bed}
  - {label: 12, name: curtain}
  - {label: 13, name: chest_of_drawers}
  - {label: 14, name: plant}
  - {label: 15, name: sink}
  - {label: 16, name: stairs}
  - {label: 17, name: ceiling}
  - {label: 18, name: toilet}
  - {label: 19, name: stool}
  - {label: 20, name: towel}
  - {label: 21, name: mirror}
  - {label: 22, name: tv_monitor}
  - {label: 23, name: shower}
  - {label: 24, name: column}
  - {label: 25, name: bathtub}
  - {label: 26, name: counter}
  - {label: 27, name: fireplace}
  - {label: 28, name: lighting}
  - {label: 29, name: beam}
  - {label: 30, name: railing}
  - {label: 31, name: shelving}
  - {label: 32, name: blinds}
  - {label: 33, name: gym_equipment}
  - {label: 34, name: seating}
  - {label: 35, name: board_panel}
  - {label: 36, name: furniture}
  - {label: 37, name: appliances}
  - {label: 38, name: clothes}
  - {label: 39, name: objects}
  - {label: 40, name: misc}
  - {label: 41, name: unlabeled}
  - {label: 42, name: piano}
  - {label: 43, name: air_conditioner}
  - {label: 44, name: person}
  - {label: 45, name: bookshelf}
  - {label: 46, name: refrigerator}
  - {label: 47, name: microwave}
  - {label: 48, name: oven}
  - {label: 49, name: laptop}
  - {label: 50, name: potted_plant}
  - {label: 51, name: vase}
