# timeline/: show files and the keyframed timeline engine (issue [timeline]).
