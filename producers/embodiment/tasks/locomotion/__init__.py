"""The quadrupeds' locomote-to-target task (paper §4.5), its expert and episodes."""
