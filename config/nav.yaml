# gridnav_ros: TurtleBot3's laser goal navigation stages over ROS 2 (docs/nav.md, docs/ros.md "The nav worlds").
#
#   ros2 launch gridnav_ros nav.launch.py stage:=4                     # train a DQN over ROS, lock-step
#   ros2 launch gridnav_ros nav.launch.py stage:=1 policy:=runs/nav1   # evaluate a policy trained headless
#   gridnav_launch --config config/nav.yaml --world nav_stage4         # from a venv
#
# A lock-step training repeats `gridnav train --env gridnav/NavStageN-v0 --algo dqn` with the same seed,
# episode for episode and weight for weight (docs/ros.md): sim_node's episode_seeds (train: one sequence, as gridnav train's; eval: seed + i, as
# gridnav play's) follows agent_node's mode unless set here.  The run folder is playable: gridnav play RUN.
/**:
  ros__parameters:
    world: nav_stage1        # nav_stage1 .. nav_stage4 (launch argument stage:=N)
    seed: 1
    episodes: 400            # docs/nav.md: the stage-1 DQN learns in 400
    algorithm: dqn           # training over ROS: dqn (the discrete stages); eval: the policy's
    stepping: lockstep       # one /cmd_vel = one step of dt; realtime: a step every dt (stepping:=realtime)

agent_node:
  ros__parameters:
    mode: train              # train | eval (eval: policy names a run folder of gridnav/NavStageN-v0)
    policy: ""
    max_steps: 0             # 0: the stage's own (500)
    dqn_options: ""          # e.g. "{hidden: [64, 64]}"
    policy_out: ""           # "": the trainer's run folder (policy.pt)

trainer_node:
  ros__parameters:
    window: 100
    out: runs
    run_dir: ""              # "": runs/<world>-<algorithm>-s<seed>-<UTC time>
    plot: true
