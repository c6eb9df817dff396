# DAgger for the decider (`localnav train dagger`; DaggerConfig in localnav_ros/training/dagger.py):
# round 0 is the teacher's traces; each later round runs the current student on new train-split
# episodes, keeps every prompt it got answered by the scripted teacher, and goes on with SFT
# (config/training/sft_cpu.yaml, from the student's adapter) on all records so far.
rounds: 3
episodes: 100           # student episodes a round (the embedded model: 53 val episodes a core-hour, scripts/bench_eval.py)
episodes_per_home: 10
seed: 1000              # round r draws its episodes with seed + r: new episodes every round
max_leg_s: 400.0
max_steps: 0            # 0: the SFT config's max_steps a round
