# driver/core: the vocabulary every component uses (namespace imurt): ImuSample and time, Expected/Error, counter
# sets, device identity, the sample-source seam.
imurt_add_component(NAME core DEPS Threads::Threads)
