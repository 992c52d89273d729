/// @file train.hpp
/// @brief The training toolkit: train::Trainer (rollouts, evaluation, logs, checkpoints,
/// exact resume), train::Options, train::Policy (a trained actor for deployment) and
/// train::evaluate, learning-curve charts, train::Imitation (behaviour cloning of a teacher).
#pragma once

#include "decpomdp/train/checkpoint.hpp"
#include "decpomdp/train/curves.hpp"
#include "decpomdp/train/evaluate.hpp"
#include "decpomdp/train/imitation.hpp"
#include "decpomdp/train/interrupt.hpp"
#include "decpomdp/train/log.hpp"
#include "decpomdp/train/options.hpp"
#include "decpomdp/train/policy.hpp"
#include "decpomdp/train/progress.hpp"
#include "decpomdp/train/trainer.hpp"
