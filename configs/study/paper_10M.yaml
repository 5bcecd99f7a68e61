# The paper's claim 1 at the paper's budget (10,000 iterations of 1,000 env steps: 10 M env steps) on
# its own reward, observation and scenario (env.scenario=null: the env's default, the paper's), set
# beside its Table 1. The learner is the scratch configuration's feed-forward one (configs/train/
# scratch.yaml: vector envs on the compiled model, 25,600 env steps an iteration, 5 epochs of
# minibatches of 4,096): the paper's LSTM learner (configs/study/paper.yaml) took about 42 minutes a
# run for 0.63 M env steps on a 2-core machine, some 11 hours for 10 M. Judged on JSBSim:
#   majppo study configs/study/paper_10M.yaml
name: paper_10M
config: configs/train/scratch.yaml
seeds: [1, 2, 3]
validation: {seed: 5000, episodes: 100}
test: {seed: 1000, episodes: 100}
baseline: true
evaluate: {name: jsbsim, set: [env.backend=jsbsim]}
rows:
  majppo: [env.scenario=null, train.iterations=391]                     # 391 x 25,600: 10.0 M env steps
  maippo: [env.scenario=null, train.iterations=391, algo.name=maippo]
compare: [[majppo, maippo]]
