shapes:
  [cube]: 1
