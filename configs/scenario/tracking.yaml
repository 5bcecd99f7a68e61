# The paper's scenario with the reward variant that pays neither for sprinting nor for obstacle contact.
reward:
  variant: tracking
