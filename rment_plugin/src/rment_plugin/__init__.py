"""RM-ENT: robust maximum-entropy behavior cloning, a learner plugin for the harness."""
