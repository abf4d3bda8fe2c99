# Logatom design of the simulated corpus (the paper's Section 3): isolated vowels (every vowel of
# the inventory), CV and V1CV2 for the reference vowels over every consonant of the inventory, and
# VCCV/VCCCV items with frequent French clusters (BREF-style frequency: obstruent + liquid, s +
# stop, stop + s, R + C, and three-consonant clusters), including /iCCy/ items with non-labial
# clusters for the anticipation comparison. Symbols are canonical (data/phonetics/fr.yaml).
language: fr
reference_vowels: [a, i, u, y]
vccv:
  - "a p l a"
  - "i p l u"
  - "y p l a"
  - "a b l i"
  - "u b l y"
  - "a k l u"
  - "i k l y"
  - "u g l a"
  - "a f l y"
  - "i f l a"
  - "a p R u"
  - "i p R i"
  - "y p R u"
  - "a b R a"
  - "u b R i"
  - "a t R i"
  - "i t R y"
  - "u t R a"
  - "a d R u"
  - "y d R i"
  - "a k R y"
  - "i k R a"
  - "a g R i"
  - "i g R y"
  - "a f R u"
  - "u f R y"
  - "a v R i"
  - "i v R u"
  - "a s t a"
  - "i s t y"
  - "u s t i"
  - "a s k u"
  - "i s k y"
  - "a s p i"
  - "u s p a"
  - "a k s i"
  - "i k s y"
  - "a k t u"
  - "i k t y"
  - "u k t a"
  - "a p t i"
  - "y p t u"
  - "a R t u"
  - "i R t y"
  - "a R k i"
  - "u R k y"
  - "a R m a"
  - "i R m u"
  - "i l t y"
  - "u l t a"
  - "a s m y"
  - "a p s u"
  - "i R l a"
  - "a l b u"
  - "a s t R i"
  - "i s t R y"
  - "u s t R a"
  - "a s k R u"
  - "i s k R y"
  - "i k s t y"
  - "a k s t u"
  - "i k s p a"
  - "a R t R y"
  - "i p l w a"
  - "i b R y"
  - "u d R i"
  - "y k l i"
  - "i f l y"
  - "a s t y"
  - "i g l y"
# What each preset of `labial simulate` generates. vowels: "all" (every vowel of the inventory)
# or a list; cv_consonants / vcv_consonants: "all" (every consonant, semivowels excluded) or a
# list; vcv_pairs: "same" (V1 = V2) or "all" (every pair of reference vowels); vccv: "all" or a
# list of the items above; train_sentences / test_sentences: how many train and test sentences of
# fr_sentences.tsv (in file order), or sentences: a list of their ids; logatoms: further items
# ("C V", "V C V", "V C C V", ...); edge_silence_s: the silence before and after each item
# (default 0.3 s).
presets:
  tiny:
    vowels: [a]
    cv_consonants: []
    vcv_consonants: [p]
    vcv_pairs: same
    vccv: ["i s t y"]
    train_sentences: 1
    test_sentences: 1
  # The demo: the paper's systematic design reduced to what its test sentence needs. The test
  # sentence is the file's first (s003, "Mon pere a plante un pommier dans le jardin.", 5
  # bilabial closures). Every vowel-to-vowel window of it (V C* V across word boundaries, and the
  # C V after its opening pause) is a logatom, so that every relevant transition of every
  # parameter is recorded in isolation; the isolated reference vowels give Eq. 2 its targets;
  # four training sentences, chosen greedily from the train split by the transitions of the test
  # sentence they hold per second of speech, give the cross-validation its four folds and the
  # transitions in running speech. Edge silences of 250 ms (>= rest_min_pause_s, so phrase
  # boundaries still count) keep the recording, and its images, short.
  demo:
    vowels: [a, i, u, y]
    cv_consonants: []
    vcv_consonants: []
    vcv_pairs: same
    vccv: []
    logatoms: ["m o~", "o~ p E", "E R a", "a p l a~", "a~ t e", "e 9~", "9~ p O", "O m j e",
               "e d a~", "a~ l @", "@ Z a", "a R d e~"]
    sentences: [s003, s074, s088, s094, s067]
    edge_silence_s: 0.25
  paper:
    vowels: all
    cv_consonants: all
    vcv_consonants: all
    vcv_pairs: all
    vccv: all
    train_sentences: 70
    test_sentences: 30
